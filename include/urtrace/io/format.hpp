#pragma once
// Parsing of user-typed values and atomic writing of output files.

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

/// What every temporary file's name holds: `.NAME.tmp-XXXXXX` (mkstemp's six characters).
inline constexpr const char* kTemporaryMarker = ".tmp-";

/// Writes `content` to `path` through a temporary file in the same directory, created with mkstemp
/// (O_CREAT | O_EXCL: never an existing file or symlink), and a rename over `path` (which
/// replaces a symlink there instead of following it), so a reader sees either the old file or the
/// whole new one. On failure throws Error(Internal) "cannot write PATH: why", leaving the old file
/// as it was and no temporary file.
void write_file_atomic(const std::filesystem::path& path, std::string_view content);

/// True for a name write_file_atomic() gives its temporaries (`.NAME.tmp-XXXXXX`).
bool is_temporary_name(const std::string& name);

/// Prepares `dir` for a run's outputs: creates it (ensure_directory) and removes its
/// summary.json, the marker of a complete run that every writer writes last.
void begin_run_outputs(const std::filesystem::path& dir);

/// Creates `dir` (and parents) if missing; throws Error(BadInput) if it exists as a non-directory
/// or cannot be created.
void ensure_directory(const std::filesystem::path& dir);

/// The whole content of a file; throws Error(BadInput) naming the file if it cannot be read.
std::string read_file(const std::filesystem::path& path);

/// `text` safe to print on a terminal in one line: control characters (newlines, ESC of terminal
/// escape codes, ...) and DEL as \n, \r, \t or \xHH, a backslash as \\.
std::string printable(std::string_view text);

/// Shortest round-trip decimal text of `v` (for CSV cells).
std::string format_double(double v);

/// The same text appended to `out` (a log of millions of cells builds no temporary strings).
void append_double(std::string& out, double v);

/// `v` with `digits` significant digits (%g), for messages.
std::string format_number(double v, int digits = 6);

/// "(x, y, z) m" with millimetre-and-below precision, for messages.
std::string format_point(const Eigen::Vector3d& p);

}  // namespace urtrace
