// `urtrace plan`, run as a user runs it.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support.hpp"
#include "urtrace/plan/potential_field.hpp"
#include "urtrace/scenario/scenario.hpp"

namespace urtrace {
namespace {

namespace fs = std::filesystem;
using testing::fresh_dir;
using testing::read_json;
using testing::run_cli;
constexpr auto* write = &testing::write_temp;

TEST(CliPlan, AResumeAfterTheObstaclesWereEditedIsRefused) {
  // the checkpoint once fingerprinted only the scenario's name: editing an obstacle between
  // Ctrl-C and --resume tuned half on one scene and half on another
  const std::string text = run_cli("scenarios --show paper-apf").out;
  const fs::path file = write("resume_apf.toml", text);
  const fs::path out = fresh_dir("plan_resume_edit");
  const std::string tune = " --tune --np 6 --generations 2 --threads 1 --quiet --out ";
  auto r = run_cli("plan " + file.string() + tune + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  ASSERT_TRUE(fs::exists(out / "checkpoint.json"));
  // a second fresh run into the same directory is refused, as tune's is
  r = run_cli("plan " + file.string() + tune + out.string());
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("--out: '" + out.string() + "' already holds a tuning checkpoint"),
            std::string::npos)
      << r.out;
  // the same scene resumes; an edited one does not
  r = run_cli("plan " + file.string() + tune + out.string() + " --resume");
  EXPECT_EQ(r.exit_code, 0) << r.out;
  std::string edited = text;
  const auto at = edited.find("radius_m = 0.05\n");
  ASSERT_NE(at, std::string::npos);
  edited.replace(at, 15, "radius_m = 0.051");  // one obstacle a millimetre larger
  write("resume_apf.toml", edited);
  r = run_cli("plan " + file.string() + tune + out.string() + " --resume");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("was written for another run: 'obstacles' was [{\"center_m\""),
            std::string::npos)
      << r.out;
}

TEST(CliPlan, PaperApfWritesPathSummaryAndPotential) {
  const fs::path out = fresh_dir("plan_paper");
  const auto r = run_cli("plan paper-apf --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = nlohmann::json::parse(std::ifstream(out / "summary.json"));
  EXPECT_EQ(j["status"], "reached");
  for (const char* k :
       {"path_length_m", "min_clearance_m", "final_error_m", "iterations", "planning_s"})
    EXPECT_TRUE(j[k].is_number()) << k;
  EXPECT_EQ(j["field"]["k_r"], 1829.0);
  std::ifstream path(out / "path.csv"), pot(out / "potential.csv");
  std::string h1, h2;
  std::getline(path, h1);
  std::getline(pot, h2);
  EXPECT_EQ(h1, "s,x_m,y_m,z_m,clearance_m");
  EXPECT_EQ(h2, "x_m,y_m,potential");
}

TEST(CliPlan, ContourModeWritesAScenarioTrackRuns) {
  const fs::path out = fresh_dir("plan_contour"), t = fresh_dir("plan_contour_track");
  ASSERT_EQ(run_cli("plan paper-pdc-apf --out " + out.string()).exit_code, 0);
  const auto r = run_cli("track " + (out / "contour.toml").string() + " --out " + t.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = nlohmann::json::parse(std::ifstream(t / "summary.json"));
  EXPECT_EQ(j["status"], "completed");
  EXPECT_EQ(j["scenario"]["contour"]["type"], "polyline");
  const auto plan = nlohmann::json::parse(std::ifstream(out / "summary.json"));
  EXPECT_EQ(plan["status"], "reached");
  EXPECT_LE(plan["equilibrium_residual_max_m"].get<double>(),
            plan["equilibrium_tolerance_m"].get<double>());
  EXPECT_GT(plan["iterations"].get<int>(), 0);
}

// the log's joint angles, one row per control step
std::vector<Joints> logged_q(const fs::path& log) {
  std::ifstream in(log);
  std::string line, cell;
  std::getline(in, line);
  std::vector<std::string> header;
  for (std::stringstream ss(line); std::getline(ss, cell, ',');) header.push_back(cell);
  const auto q1 = std::find(header.begin(), header.end(), "q1_rad") - header.begin();
  std::vector<Joints> q;
  while (std::getline(in, line)) {
    std::vector<double> row;
    for (std::stringstream ss(line); std::getline(ss, cell, ',');) row.push_back(std::stod(cell));
    Joints r;
    for (int k = 0; k < 6; ++k) r[k] = row.at(q1 + k);
    q.push_back(r);
  }
  return q;
}

TEST(CliPlan, TheTrackedArmKeepsTheMarginAlongTheBentContour) {
  // the whole arm as PDC-PID tracks the bent contour, not only the planned tool points: every
  // logged configuration's capsules against the scenario's obstacles
  const fs::path out = fresh_dir("plan_contour_arm"), t = fresh_dir("plan_contour_arm_track");
  ASSERT_EQ(run_cli("plan paper-pdc-apf --out " + out.string()).exit_code, 0);
  ASSERT_EQ(run_cli("track " + (out / "contour.toml").string() + " --out " + t.string()).exit_code,
            0);
  const Scenario s = load_scenario("paper-pdc-apf");
  const std::vector<Joints> q = logged_q(t / "log.csv");
  ASSERT_GT(q.size(), 5000u);  // 9 s and more at 1 kHz
  double worst = INFINITY;
  for (const Joints& qi : q)
    worst = std::min(worst, arm_clearance(robot_model(s.robot), qi, s.plan.obstacles));
  EXPECT_GE(worst, s.plan.descent.margin_m);
}

TEST(CliPlan, TheTunedContourFieldKeepsTheWholeArmClearNotOnlyTheTool) {
  // DE minimises the deviation, which pulls the bent contour as close to the sphere as the
  // margin allows: held to the tool alone, the flange's own capsule (radius 40 mm) then enters
  // the sphere (at this budget the tool kept 20.0 mm and the arm -20.0 mm). The fitness holds the
  // whole arm along the bent contour to the margin; checked here on the tracked run's logged
  // configurations
  const fs::path out = fresh_dir("plan_contour_tuned"), t = fresh_dir("plan_contour_tuned_track");
  const auto p =
      run_cli("plan paper-pdc-apf --tune --np 20 --generations 40 --seed 3 --out " + out.string());
  ASSERT_EQ(p.exit_code, 0) << p.out;
  const auto plan = nlohmann::json::parse(std::ifstream(out / "summary.json"));
  const Scenario s = load_scenario("paper-pdc-apf");
  const double margin = s.plan.descent.margin_m;
  ASSERT_TRUE(plan["arm_min_clearance_m"].is_number());
  EXPECT_GE(plan["arm_min_clearance_m"].get<double>(), margin - 1e-3);
  EXPECT_EQ(plan["arm_unreachable_point"], -1);
  ASSERT_EQ(run_cli("track " + (out / "contour.toml").string() + " --out " + t.string()).exit_code,
            0);
  double worst = INFINITY;
  for (const Joints& qi : logged_q(t / "log.csv"))
    worst = std::min(worst, arm_clearance(robot_model(s.robot), qi, s.plan.obstacles));
  // the tracked arm leaves the planned path by millimetres at most where the lift is steepest
  EXPECT_GE(worst, margin - 5e-3);
  // and still tracks the bent contour closely: no lift beyond what the margin asks
  EXPECT_LT(plan["deviation_mean_m"].get<double>(), 0.01);
}

const char* kScene = R"([plan]
mode = "point"
start_m = [0.45, -0.25, 0.3]
goal_m = [0.45, 0.25, 0.3]
[[obstacles]]
name = "pillar"
type = "sphere"
center_m = [%s]
radius_m = %s
)";

std::string scene(const char* centre, const char* radius) {
  char buf[512];
  std::snprintf(buf, sizeof buf, kScene, centre, radius);
  return buf;
}

TEST(CliPlan, BadScenesGetTheirExitCodes) {
  const fs::path out = fresh_dir("plan_bad");
  auto r = run_cli("plan " + write("inside.toml", scene("0.45, -0.25, 0.3", "0.05")).string() +
                   " --out " + out.string());
  EXPECT_EQ(r.exit_code, 3) << r.out;
  EXPECT_NE(r.out.find("the start (0.4500, -0.2500, 0.3000) m lies inside obstacle 'pillar'"),
            std::string::npos)
      << r.out;
  r = run_cli("plan " + write("zero.toml", scene("0.45, 0, 0.3", "0.0")).string() + " --out " +
              out.string());
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("obstacle 'pillar': radius_m must be positive, got 0"), std::string::npos)
      << r.out;
  std::string far = scene("0.45, 0, 0.5", "0.05");
  far.replace(far.find("mode = \"point\""), 14, "mode = \"whole-arm\"");
  far.replace(far.find("goal_m = [0.45, 0.25, 0.3]"), 26, "goal_m = [1.45, 0.25, 0.3]");
  r = run_cli("plan " + write("far.toml", far).string() + " --out " + out.string());
  EXPECT_EQ(r.exit_code, 3) << r.out;
  EXPECT_NE(r.out.find("is out of the arm's reach"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace urtrace
