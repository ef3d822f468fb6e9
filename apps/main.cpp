// urtrace: contour tracking for Universal Robots arms. Exit codes: 0 success, 1 internal error,
// 2 bad usage or bad input, 3 infeasible request, 130 interrupted (after a checkpoint).

#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "urtrace/error.hpp"
#include "urtrace/robot/mjcf.hpp"
#include "urtrace/version.hpp"

int main(int argc, char** argv) {
  urtrace::install_mujoco_message_handlers();
  CLI::App app{"urtrace: contour tracking with Universal Robots arms (PDC-PID, DE, APF)",
               "urtrace"};
  app.require_subcommand(1);
  app.set_version_flag("--version", URTRACE_VERSION);
  // accepted before or after any subcommand: silences progress on stderr
  app.add_flag("--quiet", urtrace::cli::quiet, "print no progress on stderr");
  app.fallthrough();
  urtrace::cli::add_kinematics_commands(app);
  urtrace::cli::add_track_commands(app);
  urtrace::cli::add_tune_commands(app);
  urtrace::cli::add_plan_commands(app);
  urtrace::cli::add_report_commands(app);
  urtrace::cli::add_paper_commands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "urtrace: %s\n", e.what());
    return 2;
  } catch (const urtrace::Error& e) {
    std::fprintf(stderr, "urtrace: %s\n", e.what());
    return e.exit_code();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "urtrace: internal error: %s\n", e.what());
    return 1;
  }
  return 0;
}
