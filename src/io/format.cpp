#include "urtrace/io/format.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>

#include <sys/stat.h>
#include <unistd.h>

#include "urtrace/error.hpp"

namespace urtrace {

std::vector<double> parse_number_list(std::string_view argument, std::string_view text,
                                      std::size_t count) {
  std::vector<double> values;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    std::string item(text.substr(
        start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    // trim blanks the shell may leave
    const auto b = item.find_first_not_of(" \t");
    const auto e = item.find_last_not_of(" \t");
    item = b == std::string::npos ? "" : item.substr(b, e - b + 1);
    if (item.empty())
      throw_bad_input(std::string(argument) + ": empty value in '" + std::string(text) + "'");
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (end != item.c_str() + item.size())
      throw_bad_input(std::string(argument) + ": '" + item + "' is not a number");
    // an overflow is ±inf; an underflow (ERANGE too) is a denormal or zero, which is finite
    if (!std::isfinite(v))
      throw_bad_input(std::string(argument) + ": '" + item + "' is not a finite number");
    values.push_back(v);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  if (count != 0 && values.size() != count)
    throw_bad_input(std::string(argument) + ": expected " + std::to_string(count) +
                    " comma-separated values, got " + std::to_string(values.size()) + " in '" +
                    std::string(text) + "'");
  return values;
}

void write_file_atomic(const std::filesystem::path& path, std::string_view content) {
  // mkstemp: a fresh name per call (O_CREAT | O_EXCL), so no planted file or symlink at the
  // temporary name is ever opened, and two writers never share one; rename() then replaces the
  // final name itself, never a file a symlink there points to
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";
  std::string tmp = (dir / ("." + path.filename().string() + kTemporaryMarker + "XXXXXX")).string();
  auto fail = [&](const std::string& what, bool created) {
    if (created) ::unlink(tmp.c_str());
    throw Error(ErrorKind::Internal, "cannot write " + path.string() + ": " + what);
  };
  const int fd = ::mkstemp(tmp.data());
  if (fd < 0)
    fail(std::string("cannot create a temporary file in ") + dir.string() + ": " +
             std::strerror(errno),
         false);
  ::fchmod(fd, 0644);
  const char* p = content.data();
  std::size_t left = content.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = errno;
      ::close(fd);
      fail(std::string("writing ") + tmp + " failed: " + std::strerror(err), true);
    }
    p += n, left -= std::size_t(n);
  }
  if (::close(fd) != 0)
    fail(std::string("closing ") + tmp + " failed: " + std::strerror(errno), true);
  if (::rename(tmp.c_str(), path.c_str()) != 0)
    fail("cannot rename " + tmp + " to it: " + std::strerror(errno), true);
}

bool is_temporary_name(const std::string& name) {
  const auto at = name.rfind(kTemporaryMarker);
  return !name.empty() && name[0] == '.' && at != std::string::npos &&
         name.size() == at + std::strlen(kTemporaryMarker) + 6;
}

void ensure_directory(const std::filesystem::path& dir) {
  std::error_code ec;
  if (std::filesystem::exists(dir, ec)) {
    if (!std::filesystem::is_directory(dir, ec))
      throw_bad_input("--out: '" + dir.string() + "' exists and is not a directory");
    return;
  }
  std::filesystem::create_directories(dir, ec);
  if (ec) throw_bad_input("--out: cannot create directory '" + dir.string() + "': " + ec.message());
}

void begin_run_outputs(const std::filesystem::path& dir) {
  ensure_directory(dir);
  std::error_code ec;
  std::filesystem::remove(dir / "summary.json", ec);
  if (ec)
    throw Error(ErrorKind::Internal,
                "cannot remove " + (dir / "summary.json").string() + ": " + ec.message());
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw_bad_input("cannot read file '" + path.string() + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string printable(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '\\') {
      out += "\\\\";
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c < 0x20 || c == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    } else {
      out += ch;
    }
  }
  return out;
}

std::string format_double(double v) {
  std::string s;
  append_double(s, v);
  return s;
}

void append_double(std::string& out, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

std::string format_number(double v, int digits) {
  char buf[40];
  const int n = std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  if (n < int(sizeof buf)) return buf;
  // more digits than the buffer holds (%.50g is 52 characters)
  std::string s(std::size_t(n) + 1, '\0');
  std::snprintf(s.data(), s.size(), "%.*g", digits, v);
  s.pop_back();
  return s;
}

std::string format_point(const Eigen::Vector3d& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.4f, %.4f, %.4f) m", p.x(), p.y(), p.z());
  return buf;
}

}  // namespace urtrace
