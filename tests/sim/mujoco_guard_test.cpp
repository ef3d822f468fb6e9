// The MuJoCo-warning guard of the test suite (tests/mujoco_guard.hpp) fails a test exactly when
// MuJoCo warned: through an mjData the test owns, through the callback for an mjData it does
// not see, and not for a clean simulation.

#include "mujoco_guard.hpp"

#include <cmath>
#include <string>

#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include "urtrace/robot/mjcf.hpp"

namespace urtrace {
namespace {

using testing::MujocoWarningGuard;

TEST(MujocoWarningGuard, ACleanSimulationPasses) {
  const MjModelPtr m = load_robot(robot_model("ur5"));
  const MjDataPtr d = make_data(*m);
  const MujocoWarningGuard guard(*d);
  for (int k = 0; k < 100; ++k) mj_step(m.get(), d.get());
  EXPECT_EQ(guard.warnings(), "");
}

TEST(MujocoWarningGuard, FailsTheTestOnAWarningCountedInItsMjData) {
  const MjModelPtr m = load_robot(robot_model("ur5"));
  const MjDataPtr d = make_data(*m);
  EXPECT_NONFATAL_FAILURE(
      {
        const MujocoWarningGuard guard(*d);
        d->qpos[2] = NAN;  // mj_step warns (bad qpos at dof 2) and resets the data
        mj_step(m.get(), d.get());
      },
      "mjData warning " + std::to_string(mjWARN_BADQPOS) +
          " ('Nan, Inf or huge value in QPOS at DOF 2. The simulation is unstable.') counted 1 "
          "time(s), 0 when the guard started");
  EXPECT_EQ(d->warning[mjWARN_BADQPOS].number, 1);
}

TEST(MujocoWarningGuard, CountsRepeatedWarningsThatTheCallbackNoLongerReports) {
  // MuJoCo calls its callback only for the first warning of a kind in an mjData: the rest are
  // only counted, and the guard reads the counters. A bad control is zeroed, not reset
  const MjModelPtr m = load_robot(robot_model("ur5"));
  const MjDataPtr d = make_data(*m);
  d->ctrl[1] = NAN;
  mj_step(m.get(), d.get());  // the first bad control: through the callback, outside the guard
  ASSERT_EQ(d->warning[mjWARN_BADCTRL].number, 1);
  std::string why;
  EXPECT_NONFATAL_FAILURE(
      {
        const MujocoWarningGuard guard(*d);
        d->ctrl[1] = NAN;
        mj_step(m.get(), d.get());
        why = guard.warnings();
      },
      "counted 2 time(s), 1 when the guard started");
  EXPECT_EQ(why.find("MuJoCo warned"), std::string::npos) << "the callback was silent: " << why;
  EXPECT_NE(why.find("mjData warning " + std::to_string(mjWARN_BADCTRL) + " ("), std::string::npos)
      << why;
}

TEST(MujocoWarningGuard, FailsTheTestOnAWarningOfAnMjDataItDoesNotSee) {
  // as inside run_track: the guard watches the callback only
  const MjModelPtr m = load_robot(robot_model("ur5"));
  EXPECT_NONFATAL_FAILURE(
      {
        const MujocoWarningGuard guard;
        const MjDataPtr hidden = make_data(*m);
        hidden->qvel[0] = INFINITY;
        mj_step(m.get(), hidden.get());
      },
      "MuJoCo warned 1 time(s) (first of a kind per mjData), the last: 'Nan, Inf or huge value "
      "in QVEL at DOF 0");
}

void other_handler(const char*) {}

TEST(MujocoWarningGuard, ReportsAReplacedHandler) {
  const MujocoWarningGuard guard;
  void (*const ours)(const char*) = mju_user_warning;
  mju_user_warning = other_handler;
  const std::string why = guard.warnings();
  mju_user_warning = ours;  // restored before the guard's own check
  EXPECT_NE(why.find("MuJoCo's warning handler was replaced"), std::string::npos) << why;
}

}  // namespace
}  // namespace urtrace
