// The export's resampling, checks and formats against analytic trajectories and independent
// computations (tests/export/clients_test.py reads the files back with real ROS clients).

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <regex>
#include <sstream>

#include "urtrace/error.hpp"
#include "urtrace/export/trajectory_export.hpp"
#include "urtrace/robot/kinematics.hpp"

namespace urtrace {
namespace {

const Joints kHome = (Joints() << 0.3, -1.6, 1.4, -1.4, -1.57, 0.2).finished();

// a quintic rest-to-rest move from q0 by `delta` over T s at 1 kHz, exact velocities, held
// `hold_s` after
SampledTrajectory quintic_move(const Joints& q0, const Joints& delta, double T, double hold_s = 0) {
  SampledTrajectory s;
  const int n = static_cast<int>(std::lround((T + hold_s) / 0.001));
  for (int i = 0; i <= n; ++i) {
    const double tau = std::min(i * 0.001 / T, 1.0);
    s.q.push_back(q0 + delta * (tau * tau * tau * (10 - 15 * tau + 6 * tau * tau)));
    s.dq.push_back(delta * (30 * tau * tau * (1 - tau) * (1 - tau) / T));
  }
  return s;
}

ExportSource source_of(const SampledTrajectory& t) {
  ExportSource s;
  s.run_kind = "test";
  s.name = "test";
  s.trajectory = t;
  s.start_q = t.q.front();
  return s;
}

std::string refusal(const ExportSource& src, const ExportSettings& settings = {}) {
  try {
    export_trajectory(src, ExportFormat::Csv, settings);
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Infeasible) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "not refused";
  return "";
}

TEST(Resample, SetPointsLieOnTheExactGridToTheFirstMultipleAfterTheEnd) {
  const SampledTrajectory t = quintic_move(kHome, Joints::Constant(0.1), 1.0037);
  for (long long period : {8'000'000LL, 2'000'000LL}) {
    const SetPoints p = resample(t, period);
    const long long end_ns = 1'003'000'000 + 700'000;  // 1003.7 ms
    EXPECT_EQ(p.size(), (end_ns + period - 1) / period + 1);
    EXPECT_EQ(p.period_ns, period);
    // a set-point at a sample instant is that sample, exactly; after the end the last is held
    for (int k = 0; k < p.size(); ++k) {
      const long long ns = k * period;
      const std::size_t i = std::min<std::size_t>(ns / 1'000'000, t.q.size() - 1);
      EXPECT_EQ(p.q[k], t.q[i]) << k;
      EXPECT_EQ(p.dq[k], t.dq[i]) << k;
    }
    EXPECT_DOUBLE_EQ(p.time_s(125), static_cast<double>(125 * period) / 1e9);
  }
}

TEST(Resample, ReproducesAnAnalyticTrajectoryWithinAMicroradian) {
  // q_j = A_j sin(ω_j t + φ_j): not a polynomial, so the quintic is only an approximation
  SampledTrajectory t;
  const Joints A = (Joints() << 0.8, 0.5, 0.6, 1.0, 1.2, 2.0).finished();
  const Joints w = (Joints() << 1.1, 0.9, 1.7, 2.3, 1.4, 1.0).finished();
  const auto q_at = [&](double time) {
    Joints q;
    for (int j = 0; j < 6; ++j) q[j] = A[j] * std::sin(w[j] * time + j);
    return q;
  };
  for (int i = 0; i <= 3000; ++i) {
    const double time = i * 0.001;
    Joints dq;
    for (int j = 0; j < 6; ++j) dq[j] = A[j] * w[j] * std::cos(w[j] * time + j);
    t.q.push_back(q_at(time));
    t.dq.push_back(dq);
  }
  for (long long period : {8'000'000LL, 2'000'000LL}) {
    const SetPoints p = resample(t, period);
    double worst = 0;
    Joints q, dq, ddq, jerk;
    for (int k = 0; k + 1 < p.size(); ++k)
      for (int s = 0; s < 40; ++s) {
        followed_signal(p, k, s / 40.0, q, dq, ddq, jerk);
        worst = std::max(worst,
                         (q - q_at(p.time_s(k) + p.period_s() * s / 40.0)).cwiseAbs().maxCoeff());
      }
    // the stated tolerance: 1e-6 rad, under a micrometre at the UR5's 0.85 m reach
    EXPECT_LT(worst, 1e-6) << period;
  }
}

TEST(Resample, TheFollowedSignalPassesThroughTheSetPoints) {
  const SetPoints p = resample(quintic_move(kHome, Joints::Constant(0.2), 0.5), 8'000'000);
  Joints q, dq, ddq, jerk;
  for (int k = 0; k + 1 < p.size(); ++k) {
    followed_signal(p, k, 0, q, dq, ddq, jerk);
    EXPECT_LT((q - p.q[k]).norm() + (dq - p.dq[k]).norm() + (ddq - p.ddq[k]).norm(), 1e-12);
    followed_signal(p, k, 1, q, dq, ddq, jerk);
    EXPECT_LT((q - p.q[k + 1]).norm(), 1e-12);
    EXPECT_LT((dq - p.dq[k + 1]).norm(), 1e-9);
    EXPECT_LT((ddq - p.ddq[k + 1]).norm(), 1e-6);
  }
}

TEST(Check, PeaksOfAQuinticMoveAreItsAnalyticOnes) {
  // Δ = 0.3 rad in 2 s: speed 15Δ/8T, acceleration 10Δ/(√3 T²), jerk 60Δ/T³
  const double D = 0.3, T = 2.0;
  Joints delta = Joints::Zero();
  delta[0] = D;
  for (int rate : {125, 500}) {
    ExportSettings settings;
    settings.robot_rate_hz = rate;
    ExportSource src = source_of(quintic_move(kHome, delta, T));
    src.robot = rate == 500 ? "ur5e" : "ur5";  // the rate is the robot's: 500 Hz is an e-Series
    const ExportResult r = export_trajectory(src, ExportFormat::Csv, settings);
    EXPECT_NEAR(r.figures.speed_peak[0], 15 * D / (8 * T), 1e-9);
    EXPECT_NEAR(r.figures.accel_peak[0], 10 * D / (std::sqrt(3.0) * T * T), 2e-3);
    EXPECT_NEAR(r.figures.jerk_peak[0], 60 * D / (T * T * T), 0.01 * 60 * D / (T * T * T));
    EXPECT_NEAR(r.figures.jerk_peak[1], 0, 1e-9);
    EXPECT_LT(r.figures.resampling_error_max_rad, 1e-9);
    EXPECT_EQ(r.points.dq.back(), Joints::Zero());
  }
}

// the torque holding the arm still, from the link masses and centres alone: the generalised
// force against gravity, Σ_i m_i g (z_{j-1} × (c_i − o_{j-1}))·e_z for every link i ≥ j
Joints static_torque(const RobotModel& robot, const Joints& q, double payload_kg,
                     const Vec3& payload_com) {
  const auto frames = link_frames(robot, q);
  std::vector<std::pair<double, Vec3>> masses;
  for (int i = 0; i < 6; ++i)
    masses.emplace_back(robot.links[i].mass_kg,
                        frames[i + 1].p + frames[i + 1].R * robot.links[i].com_m);
  masses.emplace_back(payload_kg, frames[6].p + frames[6].R * payload_com);
  Joints tau = Joints::Zero();
  for (int j = 0; j < 6; ++j)
    for (std::size_t i = j; i < masses.size(); ++i) {
      const Vec3 z = frames[j].R.col(2), r = masses[i].second - frames[j].p;
      tau[j] += masses[i].first * 9.81 * z.cross(r).z();
    }
  return tau;
}

TEST(Check, InverseDynamicsTorquesAtRestAreTheGravityTorquesWithThePayload) {
  const RobotModel& robot = robot_model("ur5");
  ExportSettings settings;
  settings.payload_kg = 3.0;
  settings.payload_com_m = Vec3(0.02, -0.01, 0.06);
  for (const Joints& q : {kHome, Joints((Joints() << 1.0, -0.4, 0.9, 0.3, 1.1, -0.7).finished())}) {
    SampledTrajectory still;
    still.q.assign(200, q);
    still.dq.assign(200, Joints::Zero());
    const ExportResult r = export_trajectory(source_of(still), ExportFormat::Csv, settings);
    const Joints expected = static_torque(robot, q, 3.0, settings.payload_com_m).cwiseAbs();
    for (int j = 0; j < 6; ++j)
      EXPECT_NEAR(r.figures.torque_peak[j], expected[j], 1e-6 * (1 + expected[j])) << j;
  }
}

TEST(Check, EveryKindOfViolationIsRefusedNamingTimeJointValueAndLimit) {
  const auto only = [](int j, double v) {
    Joints d = Joints::Zero();
    d[j] = v;
    return d;
  };
  // a joint beyond its limit (the elbow's ±π)
  Joints near_limit = kHome;
  near_limit[2] = 3.0;
  EXPECT_NE(refusal(source_of(quintic_move(near_limit, only(2, 0.3), 3.0)))
                .find("joint 3 (elbow_joint): position"),
            std::string::npos);
  // speed: 5 rad in 3 s peaks at 3.1 rad/s against 0.9 π (acceleration 3.2 rad/s², jerk 11)
  const std::string speed = refusal(source_of(quintic_move(kHome, only(0, 5.0), 3.0)));
  EXPECT_NE(speed.find("joint 1 (shoulder_pan_joint): speed"), std::string::npos) << speed;
  EXPECT_NE(speed.find("above the limit 2.82743 rad/s (0.9 x 3.14159)"), std::string::npos);
  EXPECT_NE(speed.find("time "), std::string::npos);
  // acceleration: 1.5 rad in 1.2 s peaks at 6.0 rad/s² (speed 2.3 rad/s, jerk 52 rad/s³)
  const std::string accel = refusal(source_of(quintic_move(kHome, only(3, 1.5), 1.2)));
  EXPECT_NE(accel.find("joint 4 (wrist_1_joint): acceleration"), std::string::npos) << accel;
  // jerk: 0.06 rad in 0.3 s: 133 rad/s³ at the ends (acceleration 3.8 rad/s²)
  const std::string jerk = refusal(source_of(quintic_move(kHome, only(4, 0.06), 0.3, 0.1)));
  EXPECT_NE(jerk.find("joint 5 (wrist_2_joint): jerk"), std::string::npos) << jerk;
  EXPECT_NE(jerk.find("above the bound 100 rad/s^3"), std::string::npos) << jerk;
  // torque: the rated 5 kg held with the arm stretched out, against 30 % of the limits (40 kg,
  // which once served here, is now refused first as above the UR5's rating)
  ExportSettings heavy;
  heavy.payload_kg = 5;
  heavy.torque_derating = 0.3;
  Joints out = Joints::Zero();
  out[1] = -0.2;
  SampledTrajectory still;
  still.q.assign(100, out);
  still.dq.assign(100, Joints::Zero());
  const std::string torque = refusal(source_of(still), heavy);
  EXPECT_NE(torque.find("joint 2 (shoulder_lift_joint): inverse-dynamics torque"),
            std::string::npos)
      << torque;
  EXPECT_NE(torque.find("payload 5 kg"), std::string::npos) << torque;
  // a jump the speed limit forbids, and a hidden 2π wrap
  SampledTrajectory jump = quintic_move(kHome, Joints::Zero(), 0.2, 0.2);
  for (std::size_t i = 200; i < jump.q.size(); ++i) jump.q[i][5] += 0.1;
  EXPECT_NE(refusal(source_of(jump)).find("joint 6 (wrist_3_joint): jump of 0.1 rad in one period"),
            std::string::npos);
  SampledTrajectory wrap = quintic_move(kHome, Joints::Zero(), 0.2, 0.2);
  for (std::size_t i = 200; i < wrap.q.size(); ++i) wrap.q[i][0] += 2 * M_PI - 0.01;
  EXPECT_NE(refusal(source_of(wrap)).find("joint 1 (shoulder_pan_joint): jump of 6.27319 rad"),
            std::string::npos);
  EXPECT_NE(refusal(source_of(wrap)).find("hidden 2pi wrap"), std::string::npos);
  // the first set-point away from the run's start configuration
  ExportSource moved = source_of(quintic_move(kHome, only(0, 0.1), 1.0));
  moved.start_q[3] += 1e-4;
  EXPECT_NE(refusal(moved).find("time 0 s, joint 4 (wrist_1_joint): first set-point"),
            std::string::npos);
  // not at rest at the end: a move cut at its middle
  SampledTrajectory cut = quintic_move(kHome, only(0, 0.4), 2.0);
  cut.q.resize(1001);
  cut.dq.resize(1001);
  EXPECT_NE(refusal(source_of(cut))
                .find("joint 1 (shoulder_pan_joint): the last set-point is not "
                      "at rest"),
            std::string::npos);
}

TEST(Settings, RatesAndServojParametersOutsideTheirRangesAreBadInput) {
  const auto bad = [](auto change, const std::string& field, const std::string& text) {
    ExportSettings s;
    change(s);
    try {
      s.validate();
      ADD_FAILURE() << field << " accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::BadInput);
      EXPECT_EQ(e.field(), field);
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
  };
  bad([](ExportSettings& s) { s.robot_rate_hz = 200; }, "robot_rate_hz", "200 Hz is neither 125");
  bad([](ExportSettings& s) { s.lookahead_time_s = 0.01; }, "lookahead_time_s",
      "0.01 s is outside [0.03, 0.2] s");
  bad([](ExportSettings& s) { s.servo_gain = 2500; }, "servo_gain", "2500 is outside [100, 2000]");
  bad([](ExportSettings& s) { s.accel_max_rad_s2 = 50; }, "accel_max_rad_s2", "[1e-06, 40]");
  bad([](ExportSettings& s) { s.program_name = "1x"; }, "program_name", "not a URScript name");
  bad([](ExportSettings& s) { s.speed_derating = 1.2; }, "speed_derating", "1.2");
  EXPECT_NO_THROW(ExportSettings{}.validate());
}

// q_j = A_j sin(ω_j t + φ_j) sampled at 1 kHz with exact velocities over `seconds`, from kHome
SampledTrajectory sines(double seconds) {
  SampledTrajectory t;
  const Joints A = (Joints() << 0.2, 0.15, 0.2, 0.3, 0.25, 0.4).finished();
  const Joints w = (Joints() << 1.1, 0.9, 1.7, 2.3, 1.4, 1.0).finished();
  const int n = static_cast<int>(std::lround(seconds / 0.001));
  for (int i = 0; i <= n; ++i) {
    const double time = i * 0.001;
    Joints q, dq;
    for (int j = 0; j < 6; ++j) {
      q[j] = kHome[j] + A[j] * std::sin(w[j] * time + j);
      dq[j] = A[j] * w[j] * std::cos(w[j] * time + j);
    }
    t.q.push_back(q);
    t.dq.push_back(dq);
  }
  return t;
}

TEST(Knots, AQuinticMoveNeedsOnlyItsEndsWithinTheErrorOfItsEndAccelerations) {
  // The rest-to-rest quintic is the Hermite quintic through its ends, so two knots carry it; what
  // they miss is the knots' accelerations, the samples' one-sided differences: for the velocity
  // c·(t² − 2t³/T + t⁴/T²) (c = 30·δ/T³) the second-order difference at the ends is off by
  // 4·c·dt²/T, and the Hermite basis of an end acceleration peaks at 0.01728·T² (τ²(1−τ)³/2 at
  // τ = 0.4), so the spline stays within 2 · 0.01728 · T² · 4·c·dt²/T of the move.
  Joints delta;
  delta << 0.3, -0.2, 0.25, 0.1, -0.15, 0.4;
  const double T = 1.5, dt = 0.001;
  const SampledTrajectory t = quintic_move(kHome, delta, T);
  const Knots k = fit_knots(t, 1e-6);
  ASSERT_EQ(k.size(), 2);
  EXPECT_DOUBLE_EQ(k.t_s.back(), T);
  Joints q, dq, ddq;
  for (int j = 0; j < 6; ++j) {
    const double c = 30 * std::abs(delta[j]) / (T * T * T);
    const double bound = 2 * 0.01728 * T * T * 4 * c * dt * dt / T + 1e-9;
    double worst = 0;
    for (std::size_t i = 0; i < t.q.size(); ++i) {
      k.at(static_cast<double>(i) * dt, q, dq, ddq);
      worst = std::max(worst, std::abs(q[j] - t.q[i][j]));
    }
    EXPECT_LE(worst, bound) << "joint " << j;
    EXPECT_GT(worst, bound / 20) << "joint " << j << ": the bound is not what limits the knots";
  }
}

TEST(Knots, EverySampleIsWithinTheToleranceAndATighterOneTakesMoreKnots) {
  const SampledTrajectory t = sines(4.0);
  int previous = 1;
  for (double tol : {1e-3, 1e-5, 1e-7}) {
    const Knots k = fit_knots(t, tol);
    ASSERT_GE(k.size(), 2);
    EXPECT_DOUBLE_EQ(k.t_s.front(), 0.0);
    EXPECT_DOUBLE_EQ(k.t_s.back(), 4.0);
    double worst = 0;
    Joints q, dq, ddq;
    for (std::size_t i = 0; i < t.q.size(); ++i) {
      k.at(static_cast<double>(i) * 0.001, q, dq, ddq);
      worst = std::max(worst, (q - t.q[i]).cwiseAbs().maxCoeff());
    }
    EXPECT_LE(worst, tol) << tol;
    EXPECT_GT(worst, tol / 1000) << tol << ": the knots are far denser than they need be";
    EXPECT_GT(k.size(), previous) << tol;
    EXPECT_LT(k.size(), static_cast<int>(t.q.size()) / 20) << tol;
    previous = k.size();
  }
}

// a move that is not one quintic: a quintic move out, then one half the way back, held 0.3 s
SampledTrajectory out_and_back() {
  Joints delta;
  delta << 0.3, -0.2, 0.25, 0.1, -0.15, 0.4;
  SampledTrajectory traj = quintic_move(kHome, delta, 1.0);
  const SampledTrajectory back = quintic_move(kHome + delta, -0.5 * delta, 0.7, 0.3);
  traj.q.insert(traj.q.end(), back.q.begin() + 1, back.q.end());
  traj.dq.insert(traj.dq.end(), back.dq.begin() + 1, back.dq.end());
  return traj;
}

// the URScript program's lists, read back from its text
struct ScriptKnots {
  std::vector<double> t, q, dq, ddq;
};

std::vector<double> script_list(const std::string& text, const std::string& name) {
  const std::string head = "\n  " + name + " = [";
  const std::size_t at = text.find(head);
  EXPECT_NE(at, std::string::npos) << name;
  if (at == std::string::npos) return {};
  const char* p = text.c_str() + at + head.size();
  std::vector<double> v;
  while (*p != ']') {
    char* end = nullptr;
    v.push_back(std::strtod(p, &end));
    EXPECT_NE(end, p) << name << " item " << v.size();
    if (end == p) return v;
    p = end;
    if (*p == ',') p += 2;
  }
  EXPECT_EQ(p[1], '\n') << name;
  return v;
}

// The robot's computation redone from the file's numbers alone, by another method than the
// writer's closed-form coefficients: each segment's quintic solved from its six end conditions
// as a linear system; t = k·dt, the segment the program's search finds, clamped after the last.
std::vector<Joints> evaluate_script(const ScriptKnots& f, double dt, int steps) {
  const int n = static_cast<int>(f.t.size());
  std::vector<Joints> out;
  int s = 0;
  for (int k = 0; k <= steps; ++k) {
    const double t = k * dt;
    while (s < n - 2 && t >= f.t[std::size_t(s) + 1]) ++s;
    const double h = f.t[std::size_t(s) + 1] - f.t[std::size_t(s)];
    const double x = std::min(t - f.t[std::size_t(s)], h);
    Eigen::Matrix<double, 6, 6> M;
    M << 1, 0, 0, 0, 0, 0,  //
        0, 1, 0, 0, 0, 0,   //
        0, 0, 2, 0, 0, 0,   //
        1, h, h * h, std::pow(h, 3), std::pow(h, 4), std::pow(h, 5), 0, 1, 2 * h, 3 * h * h,
        4 * std::pow(h, 3), 5 * std::pow(h, 4),  //
        0, 0, 2, 6 * h, 12 * h * h, 20 * std::pow(h, 3);
    const Eigen::FullPivLU<Eigen::Matrix<double, 6, 6>> lu(M);
    Joints q;
    for (int j = 0; j < 6; ++j) {
      const std::size_t b = std::size_t(6 * s + j);
      Eigen::Matrix<double, 6, 1> rhs;
      rhs << f.q[b], f.dq[b], f.ddq[b], f.q[b + 6], f.dq[b + 6], f.ddq[b + 6];
      const Eigen::Matrix<double, 6, 1> c = lu.solve(rhs);
      double v = 0;
      for (int i = 5; i >= 0; --i) v = v * x + c[i];
      q[j] = v;
    }
    out.push_back(q);
  }
  return out;
}

// the URScript parsed back: one def ... end, indentation, blocks closed, flat lists of the knots,
// every call's arguments in range; its on-robot interpolation, evaluated from the file's numbers,
// gives the set-points a set-point export at 125 Hz and at 500 Hz has (the same file serves
// both) within the knot tolerance
TEST(UrScript, TheKnotsOnTheRobotGiveTheSetPointsOfBothRatesWithinTheTolerance) {
  for (int rate : {125, 500}) {
    ExportSettings s;
    s.robot_rate_hz = rate;
    s.knot_tolerance_rad = 1e-6;
    s.rest_tolerance_rad_s = 0.01;
    const SampledTrajectory traj = out_and_back();
    ExportSource src = source_of(traj);
    src.robot = rate == 500 ? "ur5e" : "ur5";
    const ExportResult r = export_trajectory(src, ExportFormat::UrScript, s);
    std::istringstream in(r.content);
    std::string line;
    std::vector<std::string> lines;
    while (std::getline(in, line)) lines.push_back(line);
    ASSERT_GE(lines.size(), 3u);
    EXPECT_TRUE(std::regex_match(lines.front(), std::regex(R"(def urtrace_trajectory\(\):)")));
    EXPECT_EQ(lines.back(), "end");
    int defs = 0, opened = 0, ends = 0, servojs = 0;
    std::smatch m;
    const std::regex servoj_re(R"(servoj\(q, 0, 0, dt, ([0-9.]+), ([0-9.]+)\))");
    const std::regex movej_re(R"(movej\(q, a=([0-9.]+), v=([0-9.]+)\))");
    for (std::size_t i = 0; i < lines.size(); ++i) {
      const std::string& l = lines[i];
      EXPECT_TRUE(std::all_of(l.begin(), l.end(), [](char c) { return c >= 32 && c < 127; }))
          << "non-ASCII on line " << i;
      if (i > 0 && i + 1 < lines.size()) {
        EXPECT_EQ(l.rfind("  ", 0), 0u) << l.substr(0, 40);
      }
      EXPECT_EQ(l.find("[["), std::string::npos) << "a list of lists (a matrix) on line " << i;
      if (l.rfind("def ", 0) == 0) ++defs;
      const std::string body = l.substr(l.find_first_not_of(' '));
      const bool block =
          body.rfind("def ", 0) == 0 || body.rfind("if ", 0) == 0 || body.rfind("while ", 0) == 0;
      if (block && body.back() == ':') ++opened;
      if (body == "end") ++ends;
      if (l.size() > 200) continue;
      if (std::regex_search(l, m, servoj_re)) {
        ++servojs;
        EXPECT_GE(std::stod(m[1]), 0.03);
        EXPECT_LE(std::stod(m[1]), 0.2);
        EXPECT_GE(std::stod(m[2]), 100);
        EXPECT_LE(std::stod(m[2]), 2000);
      } else if (std::regex_search(l, m, movej_re)) {
        EXPECT_GT(std::stod(m[1]), 0);
        EXPECT_LE(std::stod(m[1]), s.accel_max_rad_s2);
        EXPECT_GT(std::stod(m[2]), 0);
        EXPECT_LE(std::stod(m[2]), 0.9 * M_PI);
      }
    }
    EXPECT_EQ(defs, 1);
    EXPECT_EQ(opened, ends);
    EXPECT_EQ(servojs, 2);  // the loop and the hold
    // the hold: the last set-point for at least the lookahead time, then stopj
    const std::regex hold_re(R"(^  while k < (\d+):$)");
    bool held = false;
    for (std::size_t i = 0; i + 4 < lines.size(); ++i)
      if (std::regex_match(lines[i], m, hold_re)) {
        held = true;
        EXPECT_GE(std::stoi(m[1]) * (rate == 125 ? 0.008 : 0.002), 0.1 - 1e-12);
        EXPECT_EQ(lines[i + 1].rfind("    servoj(q, 0, 0, dt, ", 0), 0u);
        EXPECT_EQ(lines[i + 4].rfind("  stopj(", 0), 0u);
      }
    EXPECT_TRUE(held);
    ASSERT_NE(r.content.find("\n  steps = ceil(knot_t[n - 1] / dt - 0.000001)\n"),
              std::string::npos);
    ASSERT_NE(r.content.find("\n  dt = get_steptime()\n"), std::string::npos);

    ScriptKnots f{script_list(r.content, "knot_t"), script_list(r.content, "knot_q"),
                  script_list(r.content, "knot_dq"), script_list(r.content, "knot_ddq")};
    const std::size_t n = f.t.size();
    ASSERT_GE(n, 3u);
    ASSERT_EQ(f.q.size(), 6 * n);
    ASSERT_EQ(f.dq.size(), 6 * n);
    ASSERT_EQ(f.ddq.size(), 6 * n);
    EXPECT_EQ(static_cast<int>(n), r.summary["knots"]["count"].get<int>());
    EXPECT_LT(static_cast<int>(n) * 10, r.points.size()) << "knots are not fewer than set-points";
    // the same file at either controller's step, against that rate's set-points from the run
    for (long long period : {8'000'000LL, 2'000'000LL}) {
      const SetPoints grid = resample(traj, period);
      const double dt = static_cast<double>(period) / 1e9;
      const int steps = static_cast<int>(std::ceil(f.t.back() / dt - 1e-6));
      ASSERT_EQ(steps + 1, grid.size());
      const std::vector<Joints> robot = evaluate_script(f, dt, steps);
      double worst = 0;
      for (int k = 0; k < grid.size(); ++k)
        worst =
            std::max(worst, (robot[std::size_t(k)] - grid.q[std::size_t(k)]).cwiseAbs().maxCoeff());
      EXPECT_LE(worst, 1e-6 + 1e-9) << "rate " << rate << ", evaluated at " << dt << " s";
      if (period == r.points.period_ns) {
        // and they are the set-points the export checked
        for (int k = 0; k < grid.size(); ++k)
          EXPECT_LT((robot[std::size_t(k)] - r.points.q[std::size_t(k)]).cwiseAbs().maxCoeff(),
                    1e-12)
              << k;
      }
    }
  }
}

// The limits are checked on the interpolant the robot computes, not on the knots: the peaks the
// summary reports are those of the file's spline, evaluated densely from its own numbers.
TEST(UrScript, ThePeaksAreTheOnRobotSplinesNotTheKnots) {
  ExportSettings s;
  s.knot_tolerance_rad = 1e-3;  // coarse: the spline's peaks then differ from the run's
  const SampledTrajectory traj = out_and_back();
  const ExportResult r = export_trajectory(source_of(traj), ExportFormat::UrScript, s);
  const ScriptKnots f{script_list(r.content, "knot_t"), script_list(r.content, "knot_q"),
                      script_list(r.content, "knot_dq"), script_list(r.content, "knot_ddq")};
  // speed by central differences of the file's spline at 0.1 ms
  const double h = 1e-4;
  const int steps = static_cast<int>(std::ceil(f.t.back() / h));
  const std::vector<Joints> q = evaluate_script(f, h, steps);
  Joints peak = Joints::Zero();
  for (std::size_t k = 1; k + 1 < q.size(); ++k)
    peak = peak.cwiseMax(((q[k + 1] - q[k - 1]) / (2 * h)).cwiseAbs());
  const nlohmann::json& reported = r.summary["peaks"]["speed_rad_s"];
  Joints run_peak = Joints::Zero();
  for (const Joints& v : traj.dq) run_peak = run_peak.cwiseMax(v.cwiseAbs());
  double apart = 0;  // how far the spline's peaks are from the run's: the test must tell them apart
  for (int j = 0; j < 6; ++j) {
    EXPECT_NEAR(reported[j].get<double>(), peak[j], 2e-5 * peak[j]) << j;
    apart = std::max(apart, std::abs(peak[j] - run_peak[j]) / run_peak[j]);
  }
  EXPECT_GT(apart, 1e-4);
}

TEST(Formats, BinaryFilesStartAndEndWithTheirMagic) {
  const ExportSource src = source_of(quintic_move(kHome, Joints::Constant(0.1), 0.8));
  const ExportResult bag = export_trajectory(src, ExportFormat::Ros1Bag, {});
  EXPECT_EQ(bag.content.rfind("#ROSBAG V2.0\n", 0), 0u);
  const ExportResult mcap = export_trajectory(src, ExportFormat::Mcap, {});
  const std::string magic("\x89MCAP0\r\n", 8);
  EXPECT_EQ(mcap.content.substr(0, 8), magic);
  EXPECT_EQ(mcap.content.substr(mcap.content.size() - 8), magic);
  const ExportResult csv = export_trajectory(src, ExportFormat::Csv, {});
  EXPECT_NE(csv.content.find("\nt_s,q1_rad,"), std::string::npos);
  EXPECT_EQ(parse_export_format("mcap"), ExportFormat::Mcap);
  EXPECT_THROW(parse_export_format("bag"), Error);
}

// ---- issue 19: the robot's rate, its rated payload, the tool's speed, a slower pass -----------

std::string error_of(const ExportSource& src, const ExportSettings& settings, ErrorKind kind) {
  try {
    export_trajectory(src, ExportFormat::Csv, settings);
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), kind) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "not refused";
  return "";
}

TEST(RobotRate, IsTheRobotsOwnAndAnotherIsRefusedNamingBoth) {
  EXPECT_EQ(ExportSettings{}.for_robot(robot_model("ur5")).robot_rate_hz, 125);
  EXPECT_EQ(ExportSettings{}.for_robot(robot_model("ur10")).robot_rate_hz, 125);
  EXPECT_EQ(ExportSettings{}.for_robot(robot_model("ur5e")).robot_rate_hz, 500);
  EXPECT_EQ(ExportSettings{}.for_robot(robot_model("ur3e")).robot_rate_hz, 500);
  Joints delta = Joints::Zero();
  delta[0] = 0.2;
  ExportSource src = source_of(quintic_move(kHome, delta, 1.0));
  ExportSettings s;
  s.robot_rate_hz = 500;
  EXPECT_NE(error_of(src, s, ErrorKind::BadInput)
                .find("robot_rate_hz: 500 Hz is not the ur5's servoj rate, 125 Hz"),
            std::string::npos);
  src.robot = "ur5e";
  s.robot_rate_hz = 125;
  EXPECT_NE(error_of(src, s, ErrorKind::BadInput)
                .find("robot_rate_hz: 125 Hz is not the ur5e's servoj rate, 500 Hz"),
            std::string::npos);
  // the default follows the robot: a ur5e's script checks a 2 ms step
  const ExportResult r = export_trajectory(src, ExportFormat::UrScript, {});
  EXPECT_EQ(r.summary["robot_rate_hz"], 500);
  EXPECT_EQ(r.points.period_ns, 2'000'000);
  EXPECT_NE(r.content.find("get_steptime() < 0.0019990000"), std::string::npos);
}

TEST(Payload, AboveTheRatedPayloadIsInfeasibleWithTheRating) {
  Joints delta = Joints::Zero();
  delta[0] = 0.2;
  const ExportSource src = source_of(quintic_move(kHome, delta, 1.0));
  ExportSettings s;
  s.payload_kg = 8;
  EXPECT_NE(error_of(src, s, ErrorKind::Infeasible)
                .find("payload_kg: 8 kg is above the ur5's rated payload of 5 kg"),
            std::string::npos);
  s.payload_kg = 5;
  EXPECT_NO_THROW(export_trajectory(src, ExportFormat::Csv, s));
}

TEST(ToolSpeed, APureBaseRotationMovesTheFlangeAtOmegaTimesItsRadius) {
  // the base alone turns by D in T: the flange circles the base axis at the radius forward
  // kinematics gives, so its peak speed is r · 15D/(8T) (the quintic's peak rate)
  const double D = 0.8, T = 1.5;
  Joints delta = Joints::Zero();
  delta[0] = D;
  const ExportSource src = source_of(quintic_move(kHome, delta, T));
  const Vec3 p = forward_kinematics(robot_model("ur5"), kHome).p;
  const double expected = std::hypot(p.x(), p.y()) * 15 * D / (8 * T);
  const ExportResult r = export_trajectory(src, ExportFormat::Csv, {});
  EXPECT_NEAR(r.figures.tool_speed_peak_m_s, expected, 1e-6 * expected);
  EXPECT_EQ(r.summary["peaks"]["tool_speed_m_s"], r.figures.tool_speed_peak_m_s);
  ExportSettings s;
  s.tool_speed_max_m_s = 0.9 * expected;
  EXPECT_NE(error_of(src, s, ErrorKind::Infeasible).find("the flange moves at "),
            std::string::npos);
}

TEST(TimeScale, HalfSpeedTakesTwiceAsLongAlongTheSamePath) {
  const double D = 0.3, T = 1.0;
  Joints delta = Joints::Zero();
  delta[1] = D;
  const ExportSource src = source_of(quintic_move(kHome, delta, T));
  ExportSettings s;
  s.time_scale = 0.5;
  const ExportResult r = export_trajectory(src, ExportFormat::Csv, s);
  // a quintic of 2T: speed 15D/(16T), acceleration 10D/(√3·4T²), every set-point on the path
  EXPECT_NEAR(r.figures.duration_s, 2 * T, 0.008);
  EXPECT_NEAR(r.figures.speed_peak[1], 15 * D / (16 * T), 1e-6);
  EXPECT_NEAR(r.figures.accel_peak[1], 10 * D / (std::sqrt(3.0) * 4 * T * T), 2e-3);
  for (int k = 0; k < r.points.size(); ++k) {
    const double tau = std::min(r.points.time_s(k) / (2 * T), 1.0);
    EXPECT_NEAR(r.points.q[k][1], kHome[1] + D * tau * tau * tau * (10 - 15 * tau + 6 * tau * tau),
                1e-9);
  }
  EXPECT_EQ(r.summary["time_scale"], 0.5);
  s.time_scale = 0;
  EXPECT_THROW(s.validate(), Error);
  s.time_scale = 1.5;
  EXPECT_THROW(s.validate(), Error);
}

}  // namespace
}  // namespace urtrace
