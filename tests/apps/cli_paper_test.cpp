// `urtrace paper --quick` end to end through the CLI: the study directory, the tables against
// the parts' summaries, progress on stderr, a resume that runs only what is missing and gives the
// same tables, and the refusals. Release only (ctest label `study`): the quick study runs a few
// hundred rollouts, minutes under the sanitizers; tests/scenario/paper_test.cpp covers the same
// code at tiny budgets there.

#include <filesystem>

#include <fstream>

#include <gtest/gtest.h>

#include "../paper/paper_checks.hpp"
#include "../support.hpp"

namespace urtrace {
namespace {

namespace fs = std::filesystem;
using testing::run_cli;

TEST(CliPaper, QuickStudyEndToEndAndResume) {
  const fs::path dir = testing::fresh_dir("paper_quick");
  const auto r = run_cli("paper --quick --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("paper: "), std::string::npos) << r.out;  // progress lines
  EXPECT_NE(r.out.find("% "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("s left"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("paper study: "), std::string::npos) << r.out;
  const nlohmann::json study = testing::read_json(dir / "study.json");
  EXPECT_EQ(study["settings"]["seeds"], 2);
  EXPECT_EQ(study["settings"]["quick"], true);
  EXPECT_EQ(study["settings"]["budgets"]["evaluations_per_tuning"], 40);
  for (const char* id : {"table4", "table5", "table6", "table7", "claims", "deviations"}) {
    bool found = false;
    for (const auto& t : study["tables"]) found = found || t["id"] == id;
    EXPECT_TRUE(found) << id;
  }
  for (const char* id : {"fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9", "fig10", "fig11",
                         "fig12", "fig13", "fig14", "fig15"}) {
    bool found = false;
    for (const auto& f : study["figures"]) found = found || f["id"] == id;
    EXPECT_TRUE(found) << id;
  }
  EXPECT_GT(testing::check_tables_against_parts(dir), 200);
  EXPECT_GT(testing::check_figures_against_parts(dir), 200);
  // each tuning part is an ordinary tune run directory
  const fs::path tuned = dir / "parts" / "tune-linear-ise-de-pdc-s1";
  for (const char* f : {"summary.json", "history.csv", "gains.toml", "log.csv"})
    EXPECT_TRUE(fs::exists(tuned / f)) << f;

  // refused without --resume, naming the flag
  const auto again = run_cli("paper --quick --out " + dir.string());
  EXPECT_EQ(again.exit_code, 2) << again.out;
  EXPECT_NE(again.out.find("--out"), std::string::npos) << again.out;
  EXPECT_NE(again.out.find("--resume"), std::string::npos) << again.out;

  // resume of a copy missing two parts (untimed ones: a tuning's tables carry its wall time) and
  // its tables
  const fs::path copy = testing::fresh_dir("paper_quick_resumed");
  fs::copy(dir, copy, fs::copy_options::recursive);
  fs::remove(copy / "study.json");
  fs::remove_all(copy / "tables");
  fs::remove(copy / "parts" / "step-c2" / "part.json");
  fs::remove(copy / "parts" / "pdc-ignore" / "part.json");
  const auto resumed = run_cli("paper --quick --resume --quiet --out " + copy.string());
  ASSERT_EQ(resumed.exit_code, 0) << resumed.out;
  EXPECT_NE(
      resumed.out.find("2 parts run, " + std::to_string(study["parts"].size() - 2) + " skipped"),
      std::string::npos)
      << resumed.out;
  testing::expect_same_tables(dir, copy);

  // Ctrl-C part-way: exit 130 naming the resume command; the resumed study's untimed tables and
  // figures equal the uninterrupted one's (interrupted tunings continue from their checkpoints)
  const fs::path cut = testing::fresh_dir("paper_quick_interrupted");
  const std::string cmd = std::string(URTRACE_CLI) + " paper --quick --quiet --out " + cut.string();
  const std::string stopped = testing::shell_output(
      cmd + " 2>&1 & pid=$!; sleep 3; kill -INT $pid; wait $pid; echo exit=$?");
  EXPECT_NE(stopped.find("exit=130"), std::string::npos) << stopped;
  EXPECT_NE(stopped.find("--resume"), std::string::npos) << stopped;
  EXPECT_FALSE(fs::exists(cut / "study.json"));
  const auto finished = run_cli("paper --quick --resume --quiet --out " + cut.string());
  ASSERT_EQ(finished.exit_code, 0) << finished.out;
  for (const char* t :
       {"table4", "table5", "table6", "table7", "apf_scenes", "fig14_15_cases", "steps"})
    EXPECT_EQ(testing::file_text(dir / "tables" / (std::string(t) + ".csv")),
              testing::file_text(cut / "tables" / (std::string(t) + ".csv")))
        << t;
  for (const char* f : {"fig3", "fig4", "fig5", "fig11", "fig14"})
    EXPECT_EQ(testing::file_text(dir / "figures" / (std::string(f) + ".csv")),
              testing::file_text(cut / "figures" / (std::string(f) + ".csv")))
        << f;

  // the resumed study is timed whole: both runs, summed, in study-runs.json and the timing
  const nlohmann::json whole = study["timing"];
  EXPECT_EQ(whole["runs"], 1);
  EXPECT_EQ(whole["wall_s"], whole["this_run_wall_s"]);
  const nlohmann::json timing = testing::read_json(cut / "study.json")["timing"];
  const nlohmann::json runs = testing::read_json(cut / "study-runs.json")["runs"];
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0]["complete"], false);
  EXPECT_EQ(runs[1]["complete"], true);
  EXPECT_EQ(timing["runs"], 2);
  const long long steps0 = runs[0]["rollout_steps"], steps1 = runs[1]["rollout_steps"];
  EXPECT_GT(steps0, 0);
  EXPECT_EQ(timing["rollout_steps"].get<long long>(), steps0 + steps1);
  EXPECT_DOUBLE_EQ(timing["wall_s"].get<double>(),
                   runs[0]["wall_s"].get<double>() + runs[1]["wall_s"].get<double>());
  EXPECT_EQ(timing["this_run_wall_s"], runs[1]["wall_s"]);
  // the same study in two runs simulates at least the uninterrupted run's steps (a generation
  // cut short is run again, none is skipped), the second run alone fewer
  EXPECT_GE(steps0 + steps1, whole["rollout_steps"].get<long long>());
  EXPECT_LT(steps1, whole["rollout_steps"].get<long long>());
  // each part counts every attempt at it: a part cut short and finished by the resume simulated
  // at least the uninterrupted part's steps (its first attempt's steps are not lost)
  int resumed_parts = 0;
  for (const auto& e : fs::directory_iterator(cut / "parts")) {
    const auto part = testing::read_json(e.path() / "part.json");
    const auto same = testing::read_json(dir / "parts" / e.path().filename() / "part.json");
    EXPECT_FALSE(fs::exists(e.path() / "part-progress.json")) << e.path();
    if (part["attempts"] == 1) continue;
    ++resumed_parts;
    EXPECT_EQ(part["attempts"], 2) << e.path();
    EXPECT_GE(part["rollout_steps"].get<long long>(), same["rollout_steps"].get<long long>())
        << e.path();
  }
  // (which parts a Ctrl-C after 3 s cuts depends on the machine's speed: PaperStudy.
  // AnInterruptedPartCountsEveryAttempt cuts one deterministically)
  (void)resumed_parts;
  // and the copy resumed after the first run counts that run too
  EXPECT_EQ(testing::read_json(copy / "study.json")["timing"]["runs"], 2);

  // a damaged file of the directory is named before anything runs, and the study is left as it was
  std::ofstream(copy / "study-runs.json") << "{\"runs\": [";
  const std::string before = testing::file_text(copy / "study.json");
  const auto damaged = run_cli("paper --quick --resume --quiet --out " + copy.string());
  EXPECT_EQ(damaged.exit_code, 2) << damaged.out;
  EXPECT_NE(damaged.out.find("study-runs.json: the study's runs is not valid JSON"),
            std::string::npos)
      << damaged.out;
  EXPECT_EQ(testing::file_text(copy / "study.json"), before);
}

TEST(CliPaper, BadFlagsExitTwoNamingThem) {
  const auto r = run_cli("paper --seeds 0 --out " + testing::fresh_dir("paper_bad").string());
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("--seeds"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("got 0"), std::string::npos) << r.out;
  EXPECT_EQ(run_cli("paper").exit_code, 2);
}

}  // namespace
}  // namespace urtrace
