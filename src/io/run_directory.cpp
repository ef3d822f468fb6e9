#include "urtrace/io/run_directory.hpp"

#include <cerrno>
#include <cstring>
#include <system_error>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include "urtrace/error.hpp"
#include "urtrace/io/format.hpp"

namespace urtrace {
namespace {

constexpr const char* kLockName = ".urtrace.lock";

std::string read_holder(int fd) {
  char buf[512];
  const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
  std::string s = n > 0 ? std::string(buf, std::size_t(n)) : std::string();
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s.empty() ? "an unknown process" : s;
}

}  // namespace

RunDirectory::RunDirectory(std::filesystem::path dir, const std::string& command, std::string flag)
    : dir_(std::move(dir)) {
  std::error_code ec;
  created_ = !std::filesystem::exists(dir_, ec);
  if (created_) {
    std::filesystem::create_directories(dir_, ec);
    if (ec)
      throw_bad_setting(
          "out", flag + ": cannot create directory '" + dir_.string() + "': " + ec.message());
  } else if (!std::filesystem::is_directory(dir_, ec)) {
    throw_bad_setting("out", flag + ": '" + dir_.string() + "' exists and is not a directory");
  }
  const std::filesystem::path lock = dir_ / kLockName;
  // open, lock, and check that the name still is the file locked (a holder that released it may
  // have removed it in between)
  for (int attempt = 0;; ++attempt) {
    fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (fd_ < 0) {
      const int err = errno;
      if (created_) std::filesystem::remove(dir_, ec);
      throw_bad_setting("out",
                        flag + ": cannot write in '" + dir_.string() + "': " + std::strerror(err));
    }
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const std::string holder = read_holder(fd_);
      ::close(fd_);
      fd_ = -1;
      throw_bad_setting("out", flag + ": '" + dir_.string() + "' is in use by " + holder +
                                   ": wait for it to finish or choose another directory");
    }
    struct stat a {
    }, b{};
    if (::fstat(fd_, &a) == 0 && ::lstat(lock.c_str(), &b) == 0 && a.st_ino == b.st_ino &&
        a.st_dev == b.st_dev)
      break;
    ::close(fd_);
    fd_ = -1;
    if (attempt > 100) throw Error(ErrorKind::Internal, "cannot lock " + lock.string());
  }
  const std::string holder = "urtrace " + command + " (pid " + std::to_string(::getpid()) + ")\n";
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, holder.data(), holder.size(), 0) < 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    std::filesystem::remove(lock, ec);
    if (created_) std::filesystem::remove(dir_, ec);
    throw_bad_setting("out",
                      flag + ": cannot write in '" + dir_.string() + "': " + std::strerror(err));
  }
  // what a killed run left half-written: nobody else writes here while we hold the lock
  for (const auto& e : std::filesystem::directory_iterator(dir_, ec))
    if (is_temporary_name(e.path().filename().string()) && e.is_regular_file(ec))
      std::filesystem::remove(e.path(), ec);
}

RunDirectory::~RunDirectory() {
  if (fd_ < 0) return;
  std::error_code ec;
  std::filesystem::remove(dir_ / kLockName, ec);
  ::close(fd_);
  if (created_ && !committed_) std::filesystem::remove(dir_, ec);  // only if it is empty
}

}  // namespace urtrace
