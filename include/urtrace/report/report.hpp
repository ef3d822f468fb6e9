#pragma once
// `urtrace report DIR`: one self-contained HTML page (DIR/report.html) for any run directory —
// a track, tune, plan or step run, or a study written by `urtrace paper` — or for an export
// (`urtrace report OUT.summary.json` writes OUT.report.html) with its tables (each
// number traceable to the file it comes from), its figures (plotly) and a 3D replay of the arm
// (three). The plotting code and the data are inlined, so the page opens offline from file://.

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

#include "urtrace/io/run_directory.hpp"

namespace urtrace::report {

/// The kind of run in `dir`, as its summary records it (`kind`, io/run_directory.hpp): a
/// directory's study.json (a study) or summary.json (a track, tune, plan or step run), or a
/// regular file named *.summary.json (an export's). Throws Error(BadInput) naming the directory
/// or file and what is missing or wrong when it is none of these.
RunKind detect_run_kind(const std::filesystem::path& dir);

/// Where the page of `dir` goes: DIR/report.html; for an export's OUT.summary.json,
/// OUT.report.html beside it.
std::filesystem::path report_path(const std::filesystem::path& dir, RunKind kind);

/// The page for the run in `dir`, as HTML text (nothing written). Throws Error(BadInput) naming
/// the file, the field and the value when a file the page needs is missing or malformed.
std::string report_html(const std::filesystem::path& dir);

struct ReportInfo {
  std::filesystem::path path;  ///< DIR/report.html (OUT.report.html for an export)
  RunKind kind = RunKind::Track;
  std::size_t bytes = 0;       ///< the page's size
  int figures = 0;             ///< plots and 3D views on it
  int tables = 0;              ///< tables on it
  double seconds = 0;          ///< time to read the run and write the page
  int part_pages = 0;          ///< a study's: its parts' own pages written (parts/NAME/report.html)
  std::size_t part_bytes = 0;  ///< their size together (the assets shared, not counted)
};

/// Writes DIR/report.html, or an export's OUT.report.html (through a temporary and a rename, so a
/// failed run leaves the old page). For a study, first each part's own page
/// (parts/NAME/report.html), which the study's parts table links; the study's page and its
/// parts' load the CSS, plotly and the viewer from one copy in DIR/report-assets.
ReportInfo write_report(const std::filesystem::path& dir);

/// An asset the page inlines: "plotly.js", "viewer.js" (three and the viewer, bundled at build
/// time) or "report.css"; throws Error(Internal) for another name.
std::string_view report_asset(std::string_view name);

}  // namespace urtrace::report
