// Settings validate themselves: a C++ caller gets the protection a scenario file gets, with the
// field and value named; the scenario reader adds file:line, the CLI the flag.

#include <cmath>
#include <filesystem>
#include <limits>

#include <gtest/gtest.h>

#include "urtrace/error.hpp"
#include "urtrace/io/format.hpp"
#include "urtrace/scenario/plan.hpp"
#include "urtrace/scenario/track.hpp"
#include "urtrace/scenario/tuning.hpp"

namespace urtrace {
namespace {

// the message and field of the Error that `work` throws
template <class Work>
std::pair<std::string, std::string> error_of(Work work) {
  try {
    work();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::BadInput) << e.what();
    return {e.what(), e.field()};
  }
  ADD_FAILURE() << "no error";
  return {"", ""};
}

TEST(Settings, EachStructNamesItsFieldAndValue) {
  struct Case {
    std::string field, message;
    std::function<void()> work;
  };
  const std::vector<Case> cases = {
      {"timestep_s", "timestep_s must lie in (0, 0.1] s, got 0",
       [] {
         PlantOptions o;
         o.timestep_s = 0;
         (void)load_robot(robot_model("ur5"), o);
       }},
      {"armature_kgm2", "armature_kgm2 must be finite and not negative, got -1",
       [] {
         PlantOptions o;
         o.armature_kgm2 = -1;
         o.validate();
       }},
      {"master_speed_floor_rad_s", "master_speed_floor_rad_s must be positive and finite, got 0",
       [] {
         ControllerOptions o;
         o.master_speed_floor_rad_s = 0;  // once a division by zero at rest
         Reference r;
         (void)make_controller(ControllerKind::Tdc, robot_model("ur5"), r, Gains{}, o);
       }},
      {"settle_s", "settle_s must lie in [0, 86400] s, got 1e+308",
       [] {
         RolloutSettings s;
         s.settle_s = 1e308;  // once 0 steps and every metric 0
         s.validate();
       }},
      {"k_o", "k_o must lie in [0, 1e+12], got -2",
       [] {
         FieldParameters f;
         f.k_o = -2;
         (void)plan_point(f, {}, Vec3::Zero(), Vec3::UnitX(), {});
       }},
      {"max_iterations", "max_iterations must be at least 1, got 0",
       [] {
         DescentSettings d;
         d.max_iterations = 0;
         d.validate();
       }},
      {"np", "np: de needs a population of at least 4, got 3",
       [] {
         tune::AlgorithmSettings a;
         a.np = 3;
         a.validate();
       }},
      {"integrator", "integrator must be \"euler\", \"rk4\" or \"implicit\", got \"RK4\"",
       [] { (void)parse_integrator("RK4"); }},
      {"controller", "unknown controller 'mpc' (known: pdc, tdc)",
       [] { (void)parse_controller_kind("mpc"); }},
      {"mode", "mode must be point, whole-arm or contour, got 'line'",
       [] { (void)parse_plan_mode("line"); }},
  };
  for (const Case& c : cases) {
    const auto [message, field] = error_of(c.work);
    EXPECT_EQ(field, c.field);
    EXPECT_NE(message.find(c.message), std::string::npos) << c.field << ": " << message;
  }
}

TEST(Settings, AContourTooLongToHoldIsRefusedNotWrapped) {
  // 4294967.296 s once wrapped the sample count to 1: a run that never moved, "completed"
  Scenario s = load_scenario("paper-linear");
  for (double d : {4294967.296, 9007199254740992.0, 3601.0}) {
    s.contour.duration_s = d;
    const auto [message, field] = error_of([&] { (void)prepare_track(s, ControllerKind::Tdc); });
    EXPECT_EQ(field, "duration_s");
    EXPECT_NE(message.find("the most urtrace holds"), std::string::npos) << message;
  }
}

TEST(Settings, ANonFiniteTorqueEndsTheRunAsDiverged) {
  // NaN gains once became zero torque silently
  const Scenario s = load_scenario("paper-linear");
  const TrackingModel p = prepare_track(s, ControllerKind::Tdc);
  Gains g = scenario_gains(s, ControllerKind::Tdc);
  g.kd[2] = std::numeric_limits<double>::quiet_NaN();
  const TrackRun run = run_track(p, s, g, false);
  EXPECT_EQ(run.result.status, RolloutStatus::Diverged);
  EXPECT_NE(run.result.detail.find("non-finite torque on joint 3 at t = 0.000 s"),
            std::string::npos)
      << run.result.detail;
  EXPECT_GE(run.result.metrics.iae, kFailedFitness);
}

TEST(Settings, TheScenarioReaderNamesTheFileLineAndKey) {
  const std::string base =
      read_file(std::string(URTRACE_SOURCE_DIR) + "/scenarios/paper-linear.toml");
  auto message = [&](const std::string& from, const std::string& to) {
    std::string text = base;
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    return error_of([&] { (void)parse_scenario(text, "s.toml"); }).first;
  };
  // np = 3 was once reported as "--np"
  std::string m = message("np = 30", "np = 3");
  EXPECT_NE(m.find("s.toml:47: [tune].np: de needs a population of at least 4, got 3"),
            std::string::npos)
      << m;
  // these once ran as "completed" with no motion or no steps at all
  m = message("duration_s = 2.0", "duration_s = 4294967.296");
  EXPECT_NE(m.find("[contour].duration_s: 4.29497e+06 s (and 0.5 s of settling) at 1000 Hz is more "
                   "than 600000 samples"),
            std::string::npos)
      << m;
  m = message("rate_hz = 1000.0", "rate_hz = 0.001");
  EXPECT_NE(m.find("[sim].rate_hz must lie in [10, 1000000] Hz, got 0.001"), std::string::npos)
      << m;
  m = message("settle_s = 0.5", "settle_s = 1e308");
  EXPECT_NE(m.find("[sim].settle_s must lie in [0, 86400] s, got 1e+308"), std::string::npos) << m;
  EXPECT_EQ(m.rfind("s.toml:", 0), 0u) << m;
  m = message("integrator = \"euler\"", "integrator = \"RK4\"");
  EXPECT_NE(m.find("[sim].integrator must be \"euler\", \"rk4\" or \"implicit\", got \"RK4\""),
            std::string::npos)
      << m;
}

TEST(Settings, IntegersBeyondTheirTypeAreRefusedNotWrapped) {
  const std::string scene =
      "[plan]\nmode = \"point\"\nstart_m = [0.45, -0.25, 0.3]\ngoal_m = [0.45, 0.25, 0.3]\n";
  // 2^31 iterations once became 0
  std::string m = error_of([&] {
                    (void)parse_scenario(scene + "max_iterations = 2147483648\n", "p.toml");
                  }).first;
  EXPECT_NE(m.find("p.toml:5: [plan].max_iterations must be a whole number in [1, 100000000], "
                   "got 2147483648"),
            std::string::npos)
      << m;
  // an integer literal beyond 2^53 in a float field once ended in "bad optional access": it is
  // read as the nearest double
  const std::string obstacle =
      "[[obstacles]]\ntype = \"sphere\"\ncenter_m = [0.47, 0, 0.3]\nradius_m = 0.05\n";
  const Scenario s = parse_scenario(scene + "k_a = 9007199254740993\n" + obstacle, "p.toml");
  EXPECT_EQ(s.plan.field.k_a, 9007199254740992.0);
}

}  // namespace
}  // namespace urtrace
