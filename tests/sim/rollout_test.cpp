#include "urtrace/sim/rollout.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>

#include <gtest/gtest.h>

#include "mujoco_guard.hpp"
#include "urtrace/scenario/track.hpp"

namespace urtrace {
namespace {

struct Case {
  const char* scenario;
  ControllerKind controller;
};

class BuiltInGains : public ::testing::TestWithParam<Case> {};

TEST_P(BuiltInGains, CompleteTheContourWellBelowOneMillimetre) {
  const testing::MujocoWarningGuard guard;
  const Scenario s = load_scenario(GetParam().scenario);
  const TrackingModel p = prepare_track(s, GetParam().controller);
  const TrackRun run = run_track(p, s, scenario_gains(s, GetParam().controller), true);
  const Metrics& m = run.result.metrics;
  ASSERT_EQ(run.result.status, RolloutStatus::Completed) << run.result.detail;
  // hand gains, not tuned ones: within ten times the paper's DE-tuned 1.3-8.2 µm (Table 6)
  EXPECT_LT(m.ec_max_m, 1e-4);
  RecordProperty("ec_max_um", std::to_string(m.ec_max_m * 1e6));

  // the log: one row per step, torques inside the limits, and the metrics are its sums
  const RobotModel& robot = *p.robot;
  ASSERT_EQ(run.log.rows, rollout_steps(p.reference, s.rollout));
  double iae = 0, ise = 0, mean = 0, mx = 0, sq = 0;
  for (int r = 0; r < run.log.rows; ++r) {
    for (int j = 0; j < 6; ++j)
      ASSERT_LE(std::abs(run.log.at(r, LogColumn::Tau, j)), robot.torque_max[j]);
    // the contour error is the exact distance of FK(q) from the contour
    const Vec3 x = forward_kinematics(robot, run.log.joints(r, LogColumn::Q)).p;
    const double ec = run.log.at(r, LogColumn::ContourError);
    ASSERT_NEAR(ec, p.contour.distance(x), 1e-12);
    iae += ec * p.reference.dt_s;
    ise += ec * ec * p.reference.dt_s;
    mean += ec;
    sq += ec * ec;
    mx = std::max(mx, ec);
  }
  const double n = run.log.rows;
  mean /= n;
  const double sd = std::sqrt(sq / n - mean * mean);
  EXPECT_NEAR(m.iae, iae, 1e-12 * iae + 1e-18);
  EXPECT_NEAR(m.ise, ise, 1e-9 * ise + 1e-24);
  EXPECT_NEAR(m.msdae, mean + sd + mx, 1e-9 * m.msdae);
}

// the named columns are the ones log.csv's header names, in every joint and axis
TEST(RolloutLog, NamedColumnsAreTheHeadersColumns) {
  const auto& c = log_columns();
  ASSERT_EQ(c.size(), 38u);
  EXPECT_EQ(c[int(LogColumn::Time)], "t_s");
  const std::pair<LogColumn, const char*> joints[] = {{LogColumn::QDesired, "qd%d_rad"},
                                                      {LogColumn::Q, "q%d_rad"},
                                                      {LogColumn::DqDesired, "dqd%d_rad_s"},
                                                      {LogColumn::Dq, "dq%d_rad_s"},
                                                      {LogColumn::Tau, "tau%d_Nm"}};
  for (const auto& [column, pattern] : joints)
    for (int j = 0; j < 6; ++j) {
      char name[32];
      std::snprintf(name, sizeof name, pattern, j + 1);
      EXPECT_EQ(c[std::size_t(int(column) + j)], name);
    }
  EXPECT_EQ(c[int(LogColumn::ToolDesired) + 2], "zd_m");
  EXPECT_EQ(c[int(LogColumn::Tool)], "x_m");
  EXPECT_EQ(c[int(LogColumn::ContourError)], "ec_m");
}

INSTANTIATE_TEST_SUITE_P(PaperContours, BuiltInGains,
                         ::testing::Values(Case{"paper-linear", ControllerKind::Pdc},
                                           Case{"paper-linear", ControllerKind::Tdc},
                                           Case{"paper-circular", ControllerKind::Pdc},
                                           Case{"paper-circular", ControllerKind::Tdc}),
                         [](const ::testing::TestParamInfo<Case>& i) {
                           return std::string(i.param.scenario[6] == 'l' ? "Linear" : "Circular") +
                                  (i.param.controller == ControllerKind::Pdc ? "Pdc" : "Tdc");
                         });

double ec_max(const Scenario& s, ControllerKind kind) {
  const TrackingModel p = prepare_track(s, kind);
  const TrackRun run = run_track(p, s, scenario_gains(s, kind), false);
  EXPECT_EQ(run.result.status, RolloutStatus::Completed) << s.name << " " << run.result.detail;
  return run.result.metrics.ec_max_m;
}

TEST(PositionDomain, AFallingMasterTracksAsWellAsARisingOne) {
  const testing::MujocoWarningGuard guard;
  // the circle clockwise and the line backwards: the base master falls instead of rising
  Scenario circle = load_scenario("paper-circular");
  const double ccw = ec_max(circle, ControllerKind::Pdc);
  circle.contour.ccw = false;
  const double cw = ec_max(circle, ControllerKind::Pdc);
  Scenario line = load_scenario("paper-linear");
  const double forward = ec_max(line, ControllerKind::Pdc);
  std::swap(line.contour.points_m[0], line.contour.points_m[1]);
  const double backward = ec_max(line, ControllerKind::Pdc);
  EXPECT_LT(cw, 1.2 * ccw);
  EXPECT_LT(backward, 1.2 * forward);
  RecordProperty("cw_over_ccw", std::to_string(cw / ccw));
  RecordProperty("backward_over_forward", std::to_string(backward / forward));
}

// contours the base cannot parameterise: PDC with an automatic master, against TDC
struct AutoCase {
  const char* name;
  ContourType type;
  Vec3 a, b;  // line: from, to; circle: centre, normal
  double radius_m;
  bool ccw;
};

void PrintTo(const AutoCase& c, std::ostream* os) {
  *os << c.name;
}

class AutoMaster : public ::testing::TestWithParam<AutoCase> {};

TEST_P(AutoMaster, PdcTracksAboutAsCloselyAsTdc) {
  const testing::MujocoWarningGuard guard;
  const AutoCase& c = GetParam();
  Scenario s = load_scenario("ur5-small-circle");
  s.contour.type = c.type;
  if (c.type == ContourType::Line) {
    s.contour.points_m = {c.a, c.b};
    s.contour.duration_s = 3;
  } else {
    s.contour.center_m = c.a;
    s.contour.normal = c.b;
    s.contour.radius_m = c.radius_m;
    s.contour.ccw = c.ccw;
  }
  const double pdc = ec_max(s, ControllerKind::Pdc);
  const double tdc = ec_max(s, ControllerKind::Tdc);
  // "about as closely": within half as much again (measured 0.86-1.03, README)
  EXPECT_LT(pdc, 1.5 * tdc) << c.name;
  RecordProperty("pdc_over_tdc", std::to_string(pdc / tdc));
}

INSTANTIATE_TEST_SUITE_P(
    Contours, AutoMaster,
    ::testing::Values(
        // beside the base, not enclosing its axis: the base angle swings back and forth
        AutoCase{"SmallCircle", ContourType::Circle, {0.45, 0, 0.3}, {0, 0, 1}, 0.1, true},
        // the same clockwise: against the base's natural direction
        AutoCase{
            "SmallCircleClockwise", ContourType::Circle, {0.45, 0, 0.3}, {0, 0, 1}, 0.1, false},
        // changing height: a vertical circle, a tilted one, a rising line, a vertical line
        AutoCase{"VerticalCircle", ContourType::Circle, {0.45, 0, 0.35}, {0, 1, 0}, 0.1, true},
        AutoCase{"TiltedCircle", ContourType::Circle, {0.4, 0.1, 0.35}, {0.3, 0.2, 1}, 0.12, false},
        AutoCase{"RisingLine", ContourType::Line, {0.45, -0.1, 0.2}, {0.45, 0.1, 0.45}, 0, true},
        AutoCase{"VerticalLine", ContourType::Line, {0.45, 0, 0.45}, {0.45, 0, 0.2}, 0, true}),
    [](const ::testing::TestParamInfo<AutoCase>& i) { return std::string(i.param.name); });

TEST(PositionDomain, AnOutAndBackLineHandsTheLeadOverAtItsCusp) {
  const testing::MujocoWarningGuard guard;
  // the tool runs along y and comes back: the base reverses at the vertex, where it hands the
  // lead over to itself moving the other way. The quintic timing runs over the whole polyline,
  // so the reference's velocity reverses within one sample there: both controllers leave a
  // short peak at the cusp (PDC's higher and shorter, README), so compare the integral error
  Scenario s = load_scenario("ur5-small-circle");
  s.contour.type = ContourType::Polyline;
  s.contour.points_m = {Vec3(0.45, -0.138, 0.3), Vec3(0.45, 0.138, 0.3), Vec3(0.45, 0.0, 0.3)};
  s.contour.duration_s = 4;
  const TrackingModel p = prepare_track(s, ControllerKind::Pdc);
  ASSERT_EQ(p.reference.segments.size(), 2u);
  EXPECT_EQ(p.reference.segments[0].master, p.reference.segments[1].master);
  EXPECT_EQ(p.reference.segments[0].direction, -p.reference.segments[1].direction);
  const TrackRun pdc = run_track(p, s, scenario_gains(s, ControllerKind::Pdc), false);
  const TrackingModel t = prepare_track(s, ControllerKind::Tdc);
  const TrackRun tdc = run_track(t, s, scenario_gains(s, ControllerKind::Tdc), false);
  ASSERT_EQ(pdc.result.status, RolloutStatus::Completed) << pdc.result.detail;
  ASSERT_EQ(tdc.result.status, RolloutStatus::Completed) << tdc.result.detail;
  EXPECT_LT(pdc.result.metrics.iae, 1.5 * tdc.result.metrics.iae);
  RecordProperty("iae_pdc_over_tdc",
                 std::to_string(pdc.result.metrics.iae / tdc.result.metrics.iae));
}

TEST(Rollout, IsBitForBitDeterministic) {
  const testing::MujocoWarningGuard guard;
  const Scenario s = load_scenario("paper-linear");
  const TrackingModel p = prepare_track(s, ControllerKind::Pdc);
  const Gains g = scenario_gains(s, ControllerKind::Pdc);
  const TrackRun a = run_track(p, s, g, true);
  const TrackRun b = run_track(p, s, g, true);
  ASSERT_EQ(a.log.values.size(), b.log.values.size());
  EXPECT_EQ(
      std::memcmp(a.log.values.data(), b.log.values.data(), a.log.values.size() * sizeof(double)),
      0);
  EXPECT_EQ(a.result.metrics.iae, b.result.metrics.iae);
}

TEST(Rollout, AbsurdGainsChatterAtTheTorqueLimitsButStayFiniteAndScoreWorse) {
  const testing::MujocoWarningGuard guard;
  // torque saturation bounds even absurd gains: the arm chatters near the reference
  for (ControllerKind kind : {ControllerKind::Pdc, ControllerKind::Tdc}) {
    const Scenario s = load_scenario("paper-circular");
    const TrackingModel p = prepare_track(s, kind);
    Gains g;
    g.kp.setConstant(1e9);
    g.kd.setConstant(1e7);
    g.ki.setConstant(1e9);
    const TrackRun absurd = run_track(p, s, g, false);
    const TrackRun hand = run_track(p, s, scenario_gains(s, kind), false);
    const Metrics& m = absurd.result.metrics;
    for (double v : {m.iae, m.ise, m.msdae, m.ec_max_m, m.ec_mean_m})
      EXPECT_TRUE(std::isfinite(v)) << to_string(kind);
    EXPECT_GT(m.iae, 10 * hand.result.metrics.iae) << to_string(kind);
    EXPECT_GT(m.tau_mean_abs_Nm.maxCoeff(), 100) << "bang-bang at the limits";
  }
}

TEST(Rollout, GainsThatCannotHoldTheContourDivergeWithFiniteWorstMetrics) {
  const testing::MujocoWarningGuard guard;
  for (ControllerKind kind : {ControllerKind::Pdc, ControllerKind::Tdc}) {
    for (bool feedforward : {false, true}) {
      Scenario s = load_scenario("paper-circular");
      s.controller_options.gravity_feedforward = feedforward;
      const TrackingModel p = prepare_track(s, kind);
      const TrackRun run = run_track(p, s, Gains{}, false);  // all gains zero
      EXPECT_NE(run.result.status, RolloutStatus::Completed) << to_string(kind);
      const Metrics& m = run.result.metrics;
      for (double v : {m.iae, m.ise, m.msdae, m.ec_max_m, m.ec_mean_m})
        EXPECT_TRUE(std::isfinite(v));
      EXPECT_GE(m.iae, kFailedFitness);
      EXPECT_GE(m.msdae, kFailedFitness);
      EXPECT_FALSE(run.result.detail.empty());
      EXPECT_LT(run.result.end_time_s, p.reference.duration_s());
    }
  }
}

TEST(Rollout, EarlierFailuresScoreWorse) {
  const testing::MujocoWarningGuard guard;
  Scenario s = load_scenario("paper-circular");
  const TrackingModel p = prepare_track(s, ControllerKind::Tdc);
  // zero gains: without feed-forward the arm falls at once; with it, it holds until the
  // reference has moved away
  s.controller_options.gravity_feedforward = false;
  const TrackRun early = run_track(p, s, Gains{}, false);
  s.controller_options.gravity_feedforward = true;
  const TrackRun late = run_track(p, s, Gains{}, false);
  ASSERT_NE(late.result.status, RolloutStatus::Completed);
  ASSERT_LT(early.result.end_time_s, late.result.end_time_s);
  EXPECT_GT(early.result.metrics.iae, late.result.metrics.iae);
}

}  // namespace
}  // namespace urtrace
