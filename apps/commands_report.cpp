#include <cstdio>
#include <memory>
#include <string>

#include "commands.hpp"
#include "urtrace/report/report.hpp"

namespace urtrace::cli {

void add_report_commands(CLI::App& app) {
  auto dir = std::make_shared<std::string>();
  CLI::App* r = app.add_subcommand(
      "report",
      "Write DIR/report.html: one offline page with the run's (or study's) tables, "
      "figures and a 3D replay of the arm; for an export's OUT.summary.json, OUT.report.html");
  r->add_option("dir", *dir,
                "a track, tune, plan or step run directory, a study's, or an export's "
                "OUT.summary.json")
      ->required();
  r->callback([dir] {
    const report::ReportInfo info = report::write_report(*dir);
    std::printf("%s report: %d tables, %d figures, %.1f MB in %.2f s -> %s\n", to_string(info.kind),
                info.tables, info.figures, double(info.bytes) / 1e6, info.seconds,
                info.path.string().c_str());
    if (info.part_pages > 0)
      std::printf("and its parts' pages: %d, %.1f MB (the assets shared in report-assets/)\n",
                  info.part_pages, double(info.part_bytes) / 1e6);
  });
}

}  // namespace urtrace::cli
