// `urtrace export` from the command line: exit codes, messages, and no file after a refusal.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "support.hpp"
#include "urtrace/plan/potential_field.hpp"
#include "urtrace/study/scenario.hpp"

namespace urtrace {
namespace {

namespace fs = std::filesystem;
using namespace urtrace::testing;

const fs::path& linear_run() {
  static const fs::path dir = [] {
    const fs::path d = fresh_dir("export_linear");
    const CliRun r = run_cli("track paper-linear --quiet --out " + d.string());
    EXPECT_EQ(r.exit_code, 0) << r.out;
    return d;
  }();
  return dir;
}

TEST(CliExport, WritesTheFileAndItsSummary) {
  const fs::path out = scratch_dir() / "linear.script";
  const CliRun r =
      run_cli("export " + linear_run().string() + " --format urscript --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_TRUE(fs::exists(out));
  const nlohmann::json s = read_json(out.string() + ".summary.json");
  EXPECT_EQ(s["format"], "urscript");
  EXPECT_EQ(s["trajectory"], "desired");
  EXPECT_EQ(s["set_points"], 251);  // 2 s at 8 ms, both ends
  EXPECT_EQ(s["servoj"]["t_s"], 0.008);
  EXPECT_LT(s["contour_error"]["between_max_m"].get<double>(), 1e-6);
}

TEST(CliExport, ARefusedExportExitsThreeAndLeavesNoFile) {
  const fs::path out = scratch_dir() / "refused.mcap";
  const CliRun r =
      run_cli("export " + linear_run().string() +
              " --format mcap --accel-max 0.05 --movej-accel 0.01 --out " + out.string());
  EXPECT_EQ(r.exit_code, 3) << r.out;
  EXPECT_NE(r.out.find("export refused: time "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("acceleration"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("above the bound 0.05 rad/s^2"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out.string() + ".summary.json"));
  for (const auto& e : fs::directory_iterator(scratch_dir()))
    EXPECT_EQ(e.path().filename().string().find("refused"), std::string::npos) << e.path();
}

TEST(CliExport, BadFlagsExitTwoNamingTheFlag) {
  const fs::path out = scratch_dir() / "bad.csv";
  const auto expect = [&](const std::string& flags, const std::string& text) {
    const CliRun r =
        run_cli("export " + linear_run().string() + " --out " + out.string() + " " + flags);
    EXPECT_EQ(r.exit_code, 2) << flags << ": " << r.out;
    EXPECT_NE(r.out.find(text), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(out));
  };
  expect("--format csv --robot-rate 250", "--robot-rate: 250 Hz is neither 125");
  expect("--format urscript --lookahead-time 0.5",
         "--lookahead-time: 0.5 s is outside [0.03, 0.2]");
  expect("--format urscript --gain 50", "--gain: 50 is outside [100, 2000]");
  expect("--format bag", "--format: 'bag' is not one of");
  expect("--format csv --trajectory planned", "--trajectory: 'planned'");
  const CliRun r = run_cli("export " + (scratch_dir() / "no-such-run").string() +
                           " --format csv --out " + out.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("not a urtrace run directory"), std::string::npos) << r.out;
}

TEST(CliExport, ThePlanWholeArmPathExportsAndHoldsNoSimulation) {
  const fs::path dir = fresh_dir("export_arm");
  ASSERT_EQ(run_cli("plan ur5-whole-arm --quiet --out " + dir.string()).exit_code, 0);
  const fs::path out = scratch_dir() / "arm.csv";
  const CliRun r = run_cli("export " + dir.string() + " --format csv --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const nlohmann::json s = read_json(out.string() + ".summary.json");
  EXPECT_EQ(s["run"]["kind"], "plan whole-arm");
  EXPECT_TRUE(s["contour_error"]["set_points_max_m"].is_null());
  const CliRun sim =
      run_cli("export " + dir.string() + " --format csv --trajectory simulated --check-only");
  EXPECT_EQ(sim.exit_code, 2);
  EXPECT_NE(sim.out.find("holds no simulated trajectory"), std::string::npos) << sim.out;
}

// the set-points' joint angles of an exported CSV (a comment line, a header, then rows)
std::vector<Joints> exported_q(const fs::path& csv) {
  std::ifstream in(csv);
  std::string line, cell;
  std::getline(in, line);  // "# urtrace ... export of ..."
  std::getline(in, line);  // t_s,q1_rad,...
  std::vector<Joints> q;
  while (std::getline(in, line)) {
    std::vector<double> row;
    for (std::stringstream ss(line); std::getline(ss, cell, ',');) row.push_back(std::stod(cell));
    Joints r;
    for (int j = 0; j < 6; ++j) r[j] = row.at(1 + j);
    q.push_back(r);
  }
  return q;
}

TEST(CliExport, AnArmThatWouldHitTheRunsObstacleIsRefusedNamingIt) {
  // PDC-PID on paper-pdc-apf's circle ignoring the sphere drives the arm through it: refused,
  // naming the obstacle, and nothing written
  const fs::path ignore = fresh_dir("export_ignore");
  ASSERT_EQ(run_cli("track paper-pdc-apf --quiet --out " + ignore.string()).exit_code, 0);
  const fs::path refused = scratch_dir() / "ignore.csv";
  const CliRun r = run_cli("export " + ignore.string() + " --format csv --out " + refused.string());
  EXPECT_EQ(r.exit_code, 3) << r.out;
  EXPECT_NE(r.out.find("the arm touches obstacle 'sphere'"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(refused));
}

TEST(CliExport, TheBentContourKeepsTheArmClearAtEverySetPoint) {
  // the plan's bent contour keeps the arm clear: the summary's smallest clearance (over the
  // followed signal) lies at or below every set-point's, recomputed here from the exported file
  const fs::path plan = fresh_dir("export_bent");
  ASSERT_EQ(run_cli("plan paper-pdc-apf --quiet --out " + plan.string()).exit_code, 0);
  const fs::path out = scratch_dir() / "bent.csv";
  const CliRun e = run_cli("export " + plan.string() + " --format csv --out " + out.string());
  ASSERT_EQ(e.exit_code, 0) << e.out;
  const nlohmann::json s = read_json(out.string() + ".summary.json");
  EXPECT_EQ(s["arm_clearance"]["obstacles"], 1);
  const Scenario sc = load_scenario("paper-pdc-apf");
  double at_points = INFINITY;
  for (const Joints& q : exported_q(out))
    at_points = std::min(at_points, arm_clearance(robot_model(sc.robot), q, sc.plan.obstacles));
  const double reported = s["arm_clearance"]["min_m"].get<double>();
  EXPECT_LE(reported, at_points + 1e-12);
  EXPECT_GT(reported, at_points - 1e-3);  // 8 checks a period: within a millimetre
  EXPECT_GE(reported, sc.plan.descent.margin_m);

  // the bent contour keeps the obstacles, so an export of its track is checked the same way
  EXPECT_EQ(load_scenario((plan / "contour.toml").string()).plan.obstacles.size(), 1u);
  EXPECT_NE(e.out.find("arm clearance min"), std::string::npos) << e.out;
}

}  // namespace
}  // namespace urtrace
