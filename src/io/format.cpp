#include "urtrace/io/format.hpp"

#include <atomic>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>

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
  // a name of its own per call (the pid and a counter), so that two threads writing one path
  // never share a temporary file
  static std::atomic<unsigned long> serial{0};
  std::string name = ".";
  name += path.filename().string();
  name += ".tmp";
  name += std::to_string(::getpid());
  name += "-";
  name += std::to_string(serial.fetch_add(1));
  const auto tmp = path.parent_path() / name;
  auto fail = [&](const std::string& what) {
    std::error_code ignore;
    std::filesystem::remove(tmp, ignore);
    throw Error(ErrorKind::Internal, "cannot write " + path.string() + ": " + what);
  };
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) fail(std::string("cannot create ") + tmp.string() + ": " + std::strerror(errno));
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.close();
    if (!out) fail(std::string("writing ") + tmp.string() + " failed: " + std::strerror(errno));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) fail("cannot rename " + tmp.string() + " to it: " + ec.message());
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

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw_bad_input("cannot read file '" + path.string() + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string format_double(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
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
