#include "urtrace/scenario/step.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>
#include <Eigen/Cholesky>

#include "urtrace/scenario/track.hpp"

namespace urtrace {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

TEST(StepResponses, EveryJointStepsBothWaysUnderBothControllers) {
  // a falling master once made PDC's derivative positive feedback; every joint leads here once
  // (the automatic master is the joint that moves), rising and falling
  Scenario s = load_scenario("paper-linear");
  s.master_joint = kAutoMaster;
  const Joints start = step_start_deg() * kDeg;
  for (int j = 0; j < 6; ++j)
    for (double sign : {1.0, -1.0}) {
      Joints target = start;
      target[j] += sign * 10 * kDeg;
      const auto runs = run_step_responses(s, start, target, StepShape::Ramp, 2.0,
                                           {ControllerKind::Pdc, ControllerKind::Tdc});
      for (const StepRun& r : runs) {
        EXPECT_EQ(r.result.status, RolloutStatus::Completed)
            << to_string(r.controller) << " joint " << j + 1 << " sign " << sign << ": "
            << r.result.detail;
        EXPECT_EQ(r.master, j);
        // settled within 2 % of the step before the end of the 2 s
        EXPECT_TRUE(std::isfinite(r.figures[j].settling_time_s)) << j;
      }
    }
}

TEST(StepResponses, ThePapersConfigurationsCompleteWithTheBaseAsMaster) {
  const Scenario s = load_scenario("paper-linear");  // master joint 1, as in the paper
  for (int config : {1, 2}) {
    const auto runs =
        run_step_responses(s, step_start_deg() * kDeg, paper_step_target_deg(config) * kDeg,
                           StepShape::Ramp, 3.0, {ControllerKind::Pdc, ControllerKind::Tdc});
    for (const StepRun& r : runs) {
      EXPECT_EQ(r.master, 0);
      EXPECT_EQ(r.result.status, RolloutStatus::Completed)
          << "config " << config << " " << to_string(r.controller) << ": " << r.result.detail;
    }
  }
}

TEST(StepResponses, ATrueStepIsTheResponseOfTheLinearisedArm) {
  // a small true step of the base from the upright pose under TDC-PD: about the start the arm is
  // M q̈ = Kp (q* − q) − Kd q̇ (gravity cancelled by the feed-forward, velocity products second
  // order), M MuJoCo's mass matrix there, armature included. Stepped the way MuJoCo steps
  // (semi-implicit Euler at 1 kHz), that linear model is the expected response; the base's own
  // gains are set for ζ = 0.3 on its diagonal inertia, so the step overshoots visibly
  Scenario s = load_scenario("paper-linear");
  const RobotModel& robot = robot_model(s.robot);
  const MjModelPtr model = load_robot(robot, s.plant);
  const Joints start = step_start_deg() * kDeg;
  const MjDataPtr d = make_data(*model);
  for (int j = 0; j < 6; ++j) d->qpos[j] = start[j];
  mj_forward(model.get(), d.get());
  Eigen::Matrix<double, 6, 6> M;
  mj_fullM(model.get(), M.data(), d->qM);  // symmetric: row- or column-major alike
  const double kp = 1e4, zeta = 0.3;
  Gains g = scenario_gains(s, ControllerKind::Tdc);
  g.kp[0] = kp;
  g.kd[0] = 2 * zeta * std::sqrt(kp * M(0, 0));
  g.ki.setZero();
  s.gains[ControllerKind::Tdc] = g;
  Joints target = start;
  target[0] += 0.5;  // cut to what the robot can take
  const auto runs =
      run_step_responses(s, start, target, StepShape::Step, 1.0, {ControllerKind::Tdc});
  const StepRun& r = runs.front();
  ASSERT_EQ(r.result.status, RolloutStatus::Completed) << r.result.detail;
  const double a = r.target[0] - start[0];
  // the cut keeps the PD's torque bound (kp + kd ω_n)·A at half the limit
  EXPECT_NEAR((kp + g.kd[0] * std::sqrt(kp / M(0, 0))) * a, 0.5 * robot.torque_max[0], 1e-6);
  for (int j = 1; j < 6; ++j) EXPECT_EQ(r.target[j], start[j]);

  const auto lu = M.ldlt();
  Joints x = Joints::Zero(), v = Joints::Zero(), goal = Joints::Zero();
  goal[0] = a;
  std::vector<double> y{0};
  for (int k = 1; k < r.log.rows; ++k) {
    const Joints force = g.kp.cwiseProduct(goal - x) - g.kd.cwiseProduct(v);
    v += s.plant.timestep_s * lu.solve(force);
    x += s.plant.timestep_s * v;
    y.push_back(x[0]);
  }
  const StepFigures expected = step_figures(y, {}, s.plant.timestep_s, 0, a, 1);
  const StepFigures& got = r.figures[0];
  ASSERT_GT(expected.overshoot_pct, 10);
  EXPECT_NEAR(got.overshoot_pct, expected.overshoot_pct, 0.05 * expected.overshoot_pct);
  EXPECT_NEAR(got.rise_time_s, expected.rise_time_s, 0.05 * expected.rise_time_s);
  EXPECT_NEAR(got.settling_time_s, expected.settling_time_s, 0.1 * expected.settling_time_s);
  RecordProperty("overshoot_pct", std::to_string(got.overshoot_pct));
  RecordProperty("expected_overshoot_pct", std::to_string(expected.overshoot_pct));
}

}  // namespace
}  // namespace urtrace
