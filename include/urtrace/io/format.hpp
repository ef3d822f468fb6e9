#pragma once
// Parsing of user-typed values and atomic writing of output files.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace urtrace {

/// Parses `count` comma-separated finite numbers given as `argument` ("--q"); throws
/// Error(BadInput) naming the argument and the offending value. count 0 accepts any length >= 1.
std::vector<double> parse_number_list(std::string_view argument, std::string_view text,
                                      std::size_t count);

/// What every temporary file's name holds: `.NAME.urtrace-tmp-XXXXXX` (mkstemp's six
/// characters): a name no other program gives its files, so the sweep of a killed run's
/// temporaries never removes a user's `.NAME.tmp-XXXXXX`.
inline constexpr const char* kTemporaryMarker = ".urtrace-tmp-";

/// Writes `content` to `path` through a temporary file in the same directory, created with mkstemp
/// (O_CREAT | O_EXCL: never an existing file or symlink), and a rename over `path` (which
/// replaces a symlink there instead of following it), so a reader sees either the old file or the
/// whole new one. On failure throws Error(Internal) "cannot write PATH: why", leaving the old file
/// as it was and no temporary file.
void write_file_atomic(const std::filesystem::path& path, std::string_view content);

/// True for a name write_file_atomic() gives its temporaries (`.NAME.urtrace-tmp-XXXXXX`).
bool is_temporary_name(const std::string& name);

/// Checks, before any work, that an output file can be written at `path` (given as `flag`): the
/// name absent, a regular file or a symlink (replaced, never followed), not a directory, FIFO,
/// device or socket; its directory existing and writable (probed by creating and removing a
/// temporary there). Throws Error(BadInput) starting with `flag` and naming the path.
void check_output_file(const std::filesystem::path& path, const std::string& flag);

/// `path` with its directory resolved (symlinks, `..`) and its last component kept as it is: the
/// entry a rename onto `path` replaces.
std::filesystem::path output_entry(const std::filesystem::path& path);

/// Prepares `dir` for a run's outputs: creates it (ensure_directory) and removes its
/// summary.json, the marker of a complete run that every writer writes last.
void begin_run_outputs(const std::filesystem::path& dir);

/// Creates `dir` (and parents) if missing; throws Error(BadInput) if it exists as a non-directory
/// or cannot be created.
void ensure_directory(const std::filesystem::path& dir);

/// The most read_file() reads of one file: 1 GiB (a log of kMaxSamples rows is about 0.5 GiB).
inline constexpr std::uintmax_t kMaxReadBytes = std::uintmax_t(1) << 30;

/// The whole content of a regular file (or a symlink to one) of at most `max_bytes`; throws
/// Error(BadInput) naming the file if it cannot be read, is not a regular file (a FIFO, device,
/// directory: refused without blocking) or is larger.
std::string read_file(const std::filesystem::path& path, std::uintmax_t max_bytes = kMaxReadBytes);

/// The kind of a file system entry in words ("a directory", "a FIFO", "a device", ...), for
/// messages that refuse it.
std::string file_kind(const std::filesystem::path& path);

/// `text` safe to print on a terminal in one line: control characters (newlines, ESC of terminal
/// escape codes, ...) and DEL as \n, \r, \t or \xHH, the C1 controls (U+0080 to U+009F) as
/// \uHHHH, a backslash as \\.
std::string printable(std::string_view text);

/// `text` safe inside a one-line comment of a robot program or data file (URScript, YAML, CSV):
/// printable()'s escapes, and every byte outside printable ASCII as \xHH too, so no line break of
/// any reader (YAML's U+0085, U+2028, U+2029 among them) and no invalid UTF-8 reaches the file.
std::string comment_text(std::string_view text);

/// 64-bit FNV-1a of `text` as 16 hex digits: what a run's summary records of its files and its
/// scenario, so a reader can tell one edited or damaged since (a check, not a signature).
std::string text_fnv1a64(std::string_view text);

/// Shortest round-trip decimal text of `v` (for CSV cells).
std::string format_double(double v);

/// The same text appended to `out` (a log of millions of cells builds no temporary strings).
void append_double(std::string& out, double v);

/// `v` with `digits` significant digits (%g), for messages.
std::string format_number(double v, int digits = 6);

/// "(x, y, z) m" with millimetre-and-below precision, for messages.
std::string format_point(const Eigen::Vector3d& p);

}  // namespace urtrace
