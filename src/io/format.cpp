#include "urtrace/io/format.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <system_error>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "urtrace/error.hpp"

namespace urtrace {

namespace {

std::string kind_of(mode_t mode) {
  if (S_ISREG(mode)) return "a regular file";
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode) || S_ISBLK(mode)) return "a device";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISLNK(mode)) return "a symbolic link";
  return "not a regular file";
}

}  // namespace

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
  if (name.empty() || name[0] != '.' || at == std::string::npos || at < 2 ||
      name.size() != at + std::strlen(kTemporaryMarker) + 6)
    return false;
  // mkstemp's six characters are letters and digits
  return std::all_of(name.end() - 6, name.end(),
                     [](char c) { return std::isalnum(static_cast<unsigned char>(c)); });
}

void check_output_file(const std::filesystem::path& path, const std::string& flag) {
  const std::string name = flag + ": '" + path.string() + "'";
  if (path.empty()) throw_bad_input(flag + ": empty");
  if (path.filename().empty() || path.filename() == "." || path.filename() == "..")
    throw_bad_input(name + " names a directory, not a file");
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode) && !S_ISLNK(st.st_mode))
    throw_bad_input(name + " is " + kind_of(st.st_mode) +
                    "; an output goes to a new or regular file");
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";
  struct stat d {};
  if (::stat(dir.c_str(), &d) != 0)
    throw_bad_input(name + ": its directory '" + dir.string() + "' " +
                    (errno == ENOENT ? std::string("does not exist") : std::strerror(errno)));
  if (!S_ISDIR(d.st_mode))
    throw_bad_input(name + ": '" + dir.string() + "' is " + kind_of(d.st_mode) +
                    ", not a directory");
  std::string probe =
      (dir / ("." + path.filename().string() + kTemporaryMarker + "XXXXXX")).string();
  const int fd = ::mkstemp(probe.data());
  if (fd < 0)
    throw_bad_input(name + ": cannot create a file in '" + dir.string() +
                    "': " + std::strerror(errno));
  ::close(fd);
  ::unlink(probe.c_str());
}

std::filesystem::path output_entry(const std::filesystem::path& path) {
  std::error_code ec;
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";
  std::filesystem::path resolved = std::filesystem::weakly_canonical(dir, ec);
  if (ec) resolved = std::filesystem::absolute(dir, ec).lexically_normal();
  return resolved / path.filename();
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

std::string file_kind(const std::filesystem::path& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) return "missing";
  return kind_of(st.st_mode);
}

std::string read_file(const std::filesystem::path& path, std::uintmax_t max_bytes) {
  const std::string name = "'" + path.string() + "'";
  // O_NONBLOCK: a FIFO opens at once (and is refused below) instead of waiting for a writer
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw_bad_input("cannot read file " + name + ": " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    const std::string kind = kind_of(st.st_mode);
    ::close(fd);
    throw_bad_input("cannot read file " + name + ": it is " + kind + ", not a regular file");
  }
  if (std::uintmax_t(st.st_size) > max_bytes) {
    ::close(fd);
    throw_bad_input("cannot read file " + name + ": " + std::to_string(st.st_size) +
                    " bytes, more than the " + std::to_string(max_bytes) + " urtrace reads");
  }
  std::string out(std::size_t(st.st_size), '\0');
  std::size_t have = 0;
  while (true) {
    if (have == out.size()) {
      if (out.size() > max_bytes) break;
      out.resize(std::min<std::uintmax_t>(max_bytes + 1, out.size() * 2 + 4096));
    }
    const ssize_t n = ::read(fd, out.data() + have, out.size() - have);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int err = errno;
      ::close(fd);
      throw_bad_input("cannot read file " + name + ": " + std::strerror(err));
    }
    if (n == 0) break;
    have += std::size_t(n);
  }
  ::close(fd);
  if (have > max_bytes)
    throw_bad_input("cannot read file " + name + ": more than the " + std::to_string(max_bytes) +
                    " bytes urtrace reads");
  out.resize(have);
  return out;
}

std::string printable(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char ch = text[i];
    const auto c = static_cast<unsigned char>(ch);
    const auto next = i + 1 < text.size() ? static_cast<unsigned char>(text[i + 1]) : 0;
    if (c == 0xc2 && next >= 0x80 && next <= 0x9f) {
      // a C1 control in UTF-8 (U+0080 to U+009F: CSI, NEL, ...), which some terminals obey
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", next);
      out += buf;
      ++i;
    } else if (c == '\\') {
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

std::string comment_text(std::string_view text) {
  std::string out;
  for (const char ch : printable(text)) {
    const auto c = static_cast<unsigned char>(ch);
    if (c < 0x80) {
      out += ch;
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    }
  }
  return out;
}

std::string text_fnv1a64(std::string_view text) {
  std::uint64_t h = 14695981039346656037ull;  // the FNV-1a 64 offset basis
  for (const char c : text) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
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
