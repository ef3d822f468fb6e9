#pragma once
// A run directory (--out) held by one writer at a time, whose outputs are all-or-nothing.

#include <filesystem>
#include <string>

namespace urtrace {

/// Holds an exclusive lock on a run directory while it lives: flock() on `DIR/.urtrace.lock`,
/// which names the holder (pid and command). Taking it creates DIR if missing, refuses a
/// directory another urtrace holds (Error(BadInput) naming `flag`, the directory and the holder)
/// or one it cannot write in (Error(BadInput) naming `flag`), and removes the temporaries a killed
/// run left (`.NAME.tmp-XXXXXX`). Released without commit(), it removes the lock file and, if it
/// created DIR and nothing else was written there, DIR itself: a refused run leaves --out as it
/// was. The lock is advisory: it keeps urtrace processes apart, not other programs.
class RunDirectory {
 public:
  RunDirectory(std::filesystem::path dir, const std::string& command, std::string flag = "--out");
  ~RunDirectory();
  RunDirectory(const RunDirectory&) = delete;
  RunDirectory& operator=(const RunDirectory&) = delete;

  const std::filesystem::path& path() const { return dir_; }
  /// Marks the run's outputs as written: the directory stays even if it was created.
  void commit() { committed_ = true; }

 private:
  std::filesystem::path dir_;
  int fd_ = -1;
  bool created_ = false, committed_ = false;
};

/// The name of the file whose presence marks a complete run directory: the writers remove it
/// first and write it last, so a directory without it holds an unfinished or failed run.
inline constexpr const char* kCommitMarker = "summary.json";

}  // namespace urtrace
