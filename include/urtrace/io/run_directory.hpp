#pragma once
// A run directory (--out) held by one writer at a time, whose outputs are all-or-nothing.

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace urtrace {

/// Holds an exclusive lock on a run directory while it lives: flock() on `DIR/.urtrace.lock`,
/// which names the holder (pid and command). Taking it creates DIR if missing, refuses a
/// directory another urtrace holds (Error(BadInput) naming `flag`, the directory and the holder)
/// or one it cannot write in (Error(BadInput) naming `flag`), a lock name that is a hard link or no
/// regular file, a run file name taken by a directory, FIFO or device (kRunFileNames), and removes
/// the temporaries a killed run left (`.NAME.urtrace-tmp-XXXXXX`). Released without commit(), it
/// removes the lock file and, if it created DIR and nothing else was written there, DIR itself: a
/// refused run leaves --out as it was. The lock is advisory: it keeps urtrace processes apart, not
/// other programs.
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
  void release();
  std::filesystem::path dir_;
  int fd_ = -1;
  bool created_ = false, committed_ = false;
};

/// Every file name a command writes in a run directory (DIR/NAME): the contract between the
/// writers and their readers (export, report, paper). RunDirectory refuses a directory where one
/// of these names is taken by anything but a regular file or a symlink (which is replaced).
inline constexpr const char* kRunFileNames[] = {
    "summary.json",  "log.csv",      "history.csv",         "gains.toml",     "path.csv",
    "potential.csv", "contour.toml", "checkpoint.json",     "report.html",    "step_pdc.csv",
    "step_tdc.csv",  "study.json",   "study-settings.json", "study-runs.json"};

/// The name of the file whose presence marks a complete run directory: the writers remove it
/// first and write it last, so a directory without it holds an unfinished or failed run.
inline constexpr const char* kCommitMarker = "summary.json";

/// What wrote a run directory: recorded as `kind` in its summary.json (a study's in study.json,
/// an export's in OUT.summary.json) by every writer, and the one thing its readers (report, export)
/// recognise it by. A new kind is added here, to kRunKinds and to to_string.
enum class RunKind { Track, Tune, Plan, Step, Study, Export };
inline constexpr RunKind kRunKinds[] = {RunKind::Track, RunKind::Tune,  RunKind::Plan,
                                        RunKind::Step,  RunKind::Study, RunKind::Export};
/// The name a summary records: "track", "tune", "plan", "step", "paper-study", "export".
const char* to_string(RunKind kind);

/// The kind `summary` (the JSON of `file`) records; throws Error(BadInput) naming the file when it
/// records none (a run written before urtrace recorded kinds: re-run it) or one urtrace does not
/// know.
RunKind recorded_run_kind(const nlohmann::json& summary, const std::string& file);

/// One file of a run directory: its name in the directory and its whole content.
struct RunFile {
  std::string name, text;
};

/// Writes a complete run of `kind` into `dir` (created if missing): summary.json removed first,
/// every file written atomically, then summary.json last with `kind` and `files_fnv1a64`
/// ({name: text_fnv1a64}) of every file, so that a reader (export, report) knows the run and can
/// refuse a file edited or damaged after it.
void write_run_files(const std::filesystem::path& dir, RunKind kind,
                     const std::vector<RunFile>& files, nlohmann::json summary);

/// Checks `text`, the content of file `name` of run directory `dir` whose summary is `summary`,
/// against the hash the summary records; throws Error(BadInput) naming the file when it differs
/// or the summary records none (a run written before urtrace recorded them: re-run it).
void check_run_file(const std::filesystem::path& dir, const nlohmann::json& summary,
                    const std::string& name, const std::string& text);

}  // namespace urtrace
