// urtrace: contour tracking for Universal Robots arms. Exit codes: 0 success, 1 internal error,
// 2 bad usage or bad input, 3 infeasible request, 130 interrupted (after a checkpoint).

#include <cstdio>
#include <exception>
#include <filesystem>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "urtrace/error.hpp"
#include "urtrace/io/format.hpp"
#include "urtrace/robot/mjcf.hpp"
#include "urtrace/version.hpp"

namespace {

// one line on stderr, with the user's strings in it escaped
int report(const std::string& message, int code) {
  std::fprintf(stderr, "urtrace: %s\n", urtrace::printable(message).c_str());
  return code;
}

// the first argument that is no option: the command a user typed
std::string first_word(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    if (argv[i][0] != '-') return argv[i];
  return "";
}

}  // namespace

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
  urtrace::cli::add_export_commands(app);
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
    const std::string word = first_word(argc, argv);
    if (app.get_subcommands().empty() && !word.empty()) {
      std::string known;
      for (const CLI::App* sub : app.get_subcommands({}))
        known += (known.empty() ? "" : ", ") + sub->get_name();
      return report("unknown command '" + word + "' (known: " + known + ")", 2);
    }
    return report(e.what(), 2);
  } catch (const urtrace::Error& e) {
    return report(e.what(), e.exit_code());
  } catch (const std::filesystem::filesystem_error& e) {
    // a path the user gave that the system refuses (a symlink loop, no permission): their input
    return report(e.what(), 2);
  } catch (const std::exception& e) {
    return report(std::string("internal error: ") + e.what(), 1);
  }
  return 0;
}
