#include "csv.hpp"

#include <cmath>
#include <cstdlib>

#include "urtrace/error.hpp"
#include "urtrace/io/format.hpp"

namespace urtrace::report {

int Csv::column(std::string_view name) const {
  for (std::size_t c = 0; c < header.size(); ++c)
    if (header[c] == name) return int(c);
  return -1;
}

int Csv::require(std::string_view name) const {
  const int c = column(name);
  if (c < 0)
    throw_bad_input(path.string() + ": no column '" + std::string(name) + "' (the header has " +
                    std::to_string(header.size()) + " columns)");
  return c;
}

bool parse_cell(std::string_view text, double& value) {
  if (text.empty()) return false;
  const std::string s(text);
  char* end = nullptr;
  value = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}

std::vector<double> Csv::numbers(int c) const {
  std::vector<double> v(cells.size());
  for (std::size_t r = 0; r < cells.size(); ++r) {
    const std::string& cell = cells[r][std::size_t(c)];
    if (cell.empty()) {
      v[r] = NAN;
    } else if (!parse_cell(cell, v[r])) {
      throw_bad_input(path.string() + ":" + std::to_string(r + 2) + ": column '" +
                      header[std::size_t(c)] + "': '" + cell + "' is not a number");
    }
  }
  return v;
}

Csv read_csv(const std::filesystem::path& path, std::size_t min_rows) {
  const std::string text = read_file(path);
  Csv csv;
  csv.path = path;
  std::vector<std::string> row;
  std::string cell;
  bool quoted = false, any = false;
  int line = 1;
  auto end_row = [&] {
    row.push_back(std::move(cell));
    cell.clear();
    if (csv.header.empty()) {
      csv.header = std::move(row);
    } else if (!(row.size() == 1 && row[0].empty())) {
      if (row.size() != csv.header.size())
        throw_bad_input(path.string() + ":" + std::to_string(line) + ": " +
                        std::to_string(row.size()) + " cells, the header has " +
                        std::to_string(csv.header.size()));
      csv.cells.push_back(std::move(row));
    }
    row.clear();
    any = false;
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char ch = text[i];
    if (quoted) {
      if (ch == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        cell += '"';
        ++i;
      } else if (ch == '"') {
        quoted = false;
      } else {
        if (ch == '\n') ++line;
        cell += ch;
      }
    } else if (ch == '"') {
      quoted = true;
      any = true;
    } else if (ch == ',') {
      row.push_back(std::move(cell));
      cell.clear();
      any = true;
    } else if (ch == '\n') {
      end_row();
      ++line;
    } else if (ch != '\r') {
      cell += ch;
      any = true;
    }
  }
  if (quoted) throw_bad_input(path.string() + ":" + std::to_string(line) + ": unclosed quote");
  if (any || !cell.empty() || !row.empty()) end_row();
  if (csv.header.empty() || (csv.header.size() == 1 && csv.header[0].empty()))
    throw_bad_input(path.string() + ": empty, no header row");
  if (csv.cells.size() < min_rows)
    throw_bad_input(path.string() + ": " + std::to_string(csv.cells.size()) +
                    " data rows; a run's file has at least " + std::to_string(min_rows));
  return csv;
}

}  // namespace urtrace::report
