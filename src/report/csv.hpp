#pragma once
// A small CSV reader for the run directories' files (header row, RFC 4180 quotes), with errors
// that name the file, the line and the column.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace urtrace::report {

struct Csv {
  std::filesystem::path path;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> cells;  ///< one row per data line, header.size() cells

  std::size_t rows() const { return cells.size(); }
  /// The column's index, or -1.
  int column(std::string_view name) const;
  /// The column's index; throws Error(BadInput) naming the file and the column.
  int require(std::string_view name) const;
  /// The column as numbers (an empty cell is NaN); throws Error(BadInput) naming file:line and
  /// the column for a cell that is not a number.
  std::vector<double> numbers(int column) const;
  std::vector<double> numbers(std::string_view name) const { return numbers(require(name)); }
};

/// Reads `path`; throws Error(BadInput) naming it if it cannot be read, has no header, or a row
/// has another number of cells than the header.
Csv read_csv(const std::filesystem::path& path, std::size_t min_rows = 0);

/// Parses a whole cell as a finite or non-finite double; false if it is not a number.
bool parse_cell(std::string_view text, double& value);

}  // namespace urtrace::report
