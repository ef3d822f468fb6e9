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
    fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC, 0644);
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
    if (::fstat(fd_, &a) == 0 && (!S_ISREG(a.st_mode) || a.st_nlink != 1)) {
      // a hard link to another file (or a FIFO, a device) at the lock's name: writing the
      // holder's name would truncate what it points to
      ::close(fd_);
      fd_ = -1;
      throw_bad_setting(
          "out", flag + ": '" + lock.string() + "' is not urtrace's lock file (" +
                     (S_ISREG(a.st_mode) ? "a file with another hard link" : file_kind(lock)) +
                     "): remove it");
    }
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
  // where a run writes a file, nothing else may stand (refused now, not after the work)
  for (const char* name : kRunFileNames) {
    const std::string kind = file_kind(dir_ / name);
    if (kind != "missing" && kind != "a regular file" && kind != "a symbolic link") {
      release();
      throw_bad_setting("out", flag + ": '" + (dir_ / name).string() + "' is " + kind +
                                   ", where the run writes a file: remove it or choose another "
                                   "directory");
    }
  }
}

RunDirectory::~RunDirectory() {
  release();
}

void RunDirectory::release() {
  if (fd_ < 0) return;
  std::error_code ec;
  std::filesystem::remove(dir_ / kLockName, ec);
  ::close(fd_);
  fd_ = -1;
  if (created_ && !committed_) std::filesystem::remove(dir_, ec);  // only if it is empty
}

const char* to_string(RunKind kind) {
  switch (kind) {
    case RunKind::Track:
      return "track";
    case RunKind::Tune:
      return "tune";
    case RunKind::Plan:
      return "plan";
    case RunKind::Step:
      return "step";
    case RunKind::Study:
      return "paper-study";
    case RunKind::Export:
      return "export";
  }
  return "?";
}

RunKind recorded_run_kind(const nlohmann::json& summary, const std::string& file) {
  const auto it = summary.find("kind");
  if (!summary.is_object() || it == summary.end())
    throw_bad_input(file +
                    ": records no run kind (`kind`): written before urtrace recorded run kinds, "
                    "or not by urtrace; re-run the command that wrote it");
  if (it->is_string())
    for (RunKind k : kRunKinds)
      if (it->get<std::string>() == to_string(k)) return k;
  std::string known;
  for (RunKind k : kRunKinds) known += std::string(known.empty() ? "" : ", ") + to_string(k);
  throw_bad_input(
      file + ": /kind: expected one of " + known + ", got " +
      (it->is_string() ? "'" + printable(it->get<std::string>()) + "'" : printable(it->dump())));
}

void write_run_files(const std::filesystem::path& dir, RunKind kind,
                     const std::vector<RunFile>& files, nlohmann::json summary) {
  begin_run_outputs(dir);
  summary["kind"] = to_string(kind);
  nlohmann::json hashes = nlohmann::json::object();
  for (const RunFile& f : files) {
    write_file_atomic(dir / f.name, f.text);
    hashes[f.name] = text_fnv1a64(f.text);
  }
  summary["files_fnv1a64"] = hashes;
  write_file_atomic(dir / kCommitMarker, summary.dump(2) + "\n");
}

void check_run_file(const std::filesystem::path& dir, const nlohmann::json& summary,
                    const std::string& name, const std::string& text) {
  const std::string file = (dir / name).string();
  const auto it = summary.find("files_fnv1a64");
  if (it == summary.end() || !it->is_object() || !it->contains(name) || !(*it)[name].is_string())
    throw_bad_input(file +
                    ": its run's summary.json records no hash of it (files_fnv1a64), so "
                    "it cannot be told from an edited copy: re-run the command that "
                    "wrote it");
  if ((*it)[name].get<std::string>() != text_fnv1a64(text))
    throw_bad_input(file + ": differs from the file its run wrote (summary.json files_fnv1a64 " +
                    (*it)[name].get<std::string>() + ", the file " + text_fnv1a64(text) +
                    "): edited or damaged since; re-run the command that wrote it");
}

}  // namespace urtrace
