// The `urtrace fk` and `urtrace ik` commands, run as a user runs them.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support.hpp"
#include "urtrace/robot/kinematics.hpp"

namespace urtrace {
namespace {

using testing::run_cli;

TEST(CliFk, PrintsThePoseAndFeedsIk) {
  const auto fk = run_cli("fk --robot ur5 --q 0.1,-1.2,1.3,-0.4,1.1,0.6");
  ASSERT_EQ(fk.exit_code, 0) << fk.out;
  const auto j = nlohmann::json::parse(fk.out);
  Joints q;
  q << 0.1, -1.2, 1.3, -0.4, 1.1, 0.6;
  const Pose t = forward_kinematics(robot_model("ur5"), q);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(j["position_m"][i].get<double>(), t.p[i], 1e-15);
  EXPECT_EQ(j["frame"], "base");
  ASSERT_EQ(j["pose"].size(), 6u);

  // the pose printed by fk is exactly what ik takes; the generator comes back first with a seed
  std::string pose;
  for (const auto& v : j["pose"]) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", v.get<double>());
    pose += (pose.empty() ? "" : ",") + std::string(buf);
  }
  const auto ik = run_cli("ik --robot ur5 --pose=" + pose + " --seed=0.1,-1.2,1.3,-0.4,1.1,0.6");
  ASSERT_EQ(ik.exit_code, 0) << ik.out;
  const auto k = nlohmann::json::parse(ik.out);
  EXPECT_EQ(k["status"], "solved");
  ASSERT_GE(k["solutions"].size(), 1u);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(k["solutions"][0]["q_rad"][i].get<double>(), q[i], 1e-9);
  EXPECT_TRUE(k["solutions"][0]["branch"].contains("elbow"));
}

TEST(CliFk, BaseLinkFrameTurnsByPi) {
  const auto a = nlohmann::json::parse(run_cli("fk --q 0,0,0,0,0,0").out);
  const auto b = nlohmann::json::parse(run_cli("fk --q 0,0,0,0,0,0 --frame base_link").out);
  EXPECT_NEAR(a["position_m"][0].get<double>(), -b["position_m"][0].get<double>(), 1e-15);
  EXPECT_EQ(b["frame"], "base_link");
}

TEST(CliIk, RpyFlagReadsRollPitchYaw) {
  const auto r = run_cli("ik --pose 0.4,0.1,0.3,3.141592653589793,0,0 --rpy");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(nlohmann::json::parse(r.out)["solutions"].size(), 8u);
}

TEST(CliIk, UnreachablePoseExitsWith3AndSaysByHowMuch) {
  const auto r = run_cli("ik --robot ur5 --pose 1.5,0,0.3,3.14159,0,0");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.out.find("urtrace: pose unreachable: out of reach by"), std::string::npos) << r.out;
  const auto s = run_cli("ik --robot ur5 --pose 0,0,0.6,3.141592653589793,0,0");
  EXPECT_EQ(s.exit_code, 3);
  EXPECT_NE(s.out.find("inside the shoulder cylinder"), std::string::npos) << s.out;
}

TEST(CliIk, WristSingularPoseSaysSo) {
  const auto fk = nlohmann::json::parse(run_cli("fk --q 0.3,-1,1.2,-0.7,0,0.4").out);
  std::string pose;
  for (const auto& v : fk["pose"]) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", v.get<double>());
    pose += (pose.empty() ? "" : ",") + std::string(buf);
  }
  const auto r = run_cli("ik --pose=" + pose + " --seed=0.3,-1,1.2,-0.7,0,0.4");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["status"], "singular");
  EXPECT_NE(j["reason"].get<std::string>().find("q6 is free"), std::string::npos);
}

struct BadInput {
  const char* args;
  const char* message;
};

class CliBadInput : public ::testing::TestWithParam<BadInput> {};

TEST_P(CliBadInput, ExitsWith2AndNamesTheArgumentAndValue) {
  const auto r = run_cli(GetParam().args);
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find(GetParam().message), std::string::npos) << r.out;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << "one line: " << r.out;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, CliBadInput,
    ::testing::Values(
        BadInput{"fk --q 1,2,3,4,5",
                 "--q: expected 6 comma-separated values, got 5 in '1,2,3,4,5'"},
        BadInput{"fk --q 1,2,x,4,5,6", "--q: 'x' is not a number"},
        BadInput{"fk --q 1,2,nan,4,5,6", "--q: 'nan' is not a finite number"},
        BadInput{"fk --q 1,2,inf,4,5,6", "--q: 'inf' is not a finite number"},
        BadInput{"fk --robot ur7 --q 0,0,0,0,0,0", "unknown robot 'ur7'"},
        BadInput{"fk --q 0,0,0,0,0,0 --frame world", "--frame: unknown frame 'world'"},
        BadInput{"ik --pose 0.4,0.1,0.3,3.1,0", "--pose: expected 6 comma-separated values"},
        BadInput{"ik --pose 0.4,0.1,0.3,3.1,0,0 --seed 1,2", "--seed: expected 6"},
        BadInput{"ik --pose 0.4,0.1,1e999,3.1,0,0", "--pose: '1e999' is not a finite number"},
        BadInput{"ik", "--pose is required"}),
    [](const ::testing::TestParamInfo<BadInput>& param_info) {
      return "case" + std::to_string(param_info.index);
    });

}  // namespace
}  // namespace urtrace
