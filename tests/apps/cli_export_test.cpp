// `urtrace export` from the command line: exit codes, messages, and no file after a refusal.

#include <gtest/gtest.h>

#include <filesystem>

#include "support.hpp"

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

}  // namespace
}  // namespace urtrace
