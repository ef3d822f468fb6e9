#include "urtrace/robot/kinematics.hpp"

#include <bit>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <utility>

#include <gtest/gtest.h>

#include "support.hpp"
#include "urtrace/error.hpp"

namespace urtrace {
namespace {

constexpr double kPi = std::numbers::pi;

double rotation_error(const Mat3& a, const Mat3& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

bool same_modulo_2pi(const Joints& a, const Joints& b, double tol) {
  for (int j = 0; j < 6; ++j)
    if (std::abs(wrap_angle(a[j] - b[j])) > tol) return false;
  return true;
}

TEST(ForwardKinematics, ZeroConfigurationMatchesTheClosedForm) {
  // reference/ur5.md §1.1: at q = 0 the flange is at (a2 + a3, -(d4 + d6), d1 - d5)
  // = (-0.81725, -0.19145, -0.005491) (the page rounds z to -0.00549)
  const RobotModel& ur5 = robot_model("ur5");
  const Pose t = forward_kinematics(ur5, Joints::Zero());
  EXPECT_NEAR(t.p.x(), -0.81725, 1e-15);
  EXPECT_NEAR(t.p.y(), -0.19145, 1e-15);
  EXPECT_NEAR(t.p.z(), -0.005491, 1e-15);
}

TEST(InverseKinematics, EverySolutionReproducesThePoseAndTheGeneratorIsAmongThem) {
  std::mt19937_64 rng(20261213);
  for (const std::string name : {"ur5", "ur5e", "ur3", "ur10"}) {
    const RobotModel& robot = robot_model(name);
    const int trials = name == "ur5" ? 10000 : 2000;
    int found = 0, total_solutions = 0;
    double worst_p = 0, worst_r = 0, worst_q = 0;
    for (int t = 0; t < trials; ++t) {
      const Joints q = testing::random_joints(rng);
      const Pose pose = forward_kinematics(robot, q);
      const IkResult ik = inverse_kinematics(robot, pose);
      ASSERT_NE(ik.status, IkStatus::Unreachable) << name << " trial " << t;
      ASSERT_GE(ik.count, 1);
      double best = INFINITY;
      for (int i = 0; i < ik.count; ++i) {
        const Pose back = forward_kinematics(robot, ik.solutions[i].q);
        worst_p = std::max(worst_p, (back.p - pose.p).cwiseAbs().maxCoeff());
        worst_r = std::max(worst_r, rotation_error(back.R, pose.R));
        for (int k = 0; k < i; ++k)
          EXPECT_FALSE(same_modulo_2pi(ik.solutions[i].q, ik.solutions[k].q, 1e-9))
              << "duplicate solutions, trial " << t;
        double gap = 0;
        for (int j = 0; j < 6; ++j)
          gap = std::max(gap, std::abs(wrap_angle(ik.solutions[i].q[j] - q[j])));
        best = std::min(best, gap);
      }
      worst_q = std::max(worst_q, best);
      found += best < 1e-6;
      total_solutions += ik.count;
    }
    EXPECT_LT(worst_p, 1e-9) << name;
    EXPECT_LT(worst_r, 1e-9) << name;
    EXPECT_EQ(found, trials) << name << ": worst angle gap " << worst_q;
    RecordProperty(name + "_mean_solutions", std::to_string(double(total_solutions) / trials));
  }
}

TEST(InverseKinematics, BranchLabelsMatchTheArmGeometryOfEachSolution) {
  // the labels from the link frames of each returned solution, not from the solver's algebra:
  // elbow up = the elbow (frame-2 origin) above the shoulder-wrist line (frames 1 and 3) in the
  // vertical plane of the arm; shoulder left = the +acos branch of q1 = atan2(wy, wx) ± ψ + π/2
  // with w the wrist centre (frame-5 origin); wrist flip = q5 < 0
  std::mt19937_64 rng(20261215);
  for (const std::string name : {"ur5", "ur10e"}) {
    const RobotModel& robot = robot_model(name);
    int checked = 0, up = 0, left = 0;
    for (int t = 0; t < 2000; ++t) {
      const IkResult ik =
          inverse_kinematics(robot, forward_kinematics(robot, testing::random_joints(rng)));
      for (const IkSolution& s : ik) {
        const auto f = link_frames(robot, s.q);
        const Vec3 sh = f[1].p, e = f[2].p, w = f[3].p;
        const Vec3 dir = (w - sh).normalized();
        const Vec3 vertical = Vec3::UnitZ() - Vec3::UnitZ().dot(dir) * dir;
        if (vertical.norm() < 1e-6) continue;  // arm nearly vertical: the label is a convention
        const double height = (e - sh).dot(vertical.normalized());
        if (std::abs(height) < 1e-9) continue;  // elbow stretched or folded
        EXPECT_EQ(s.branch.elbow_up, height > 0) << name << " trial " << t;
        const Vec3 wc = f[5].p;
        const double offset = wrap_angle(s.q[0] - std::atan2(wc.y(), wc.x()) - kPi / 2);
        if (std::abs(offset) > 1e-9 && std::abs(std::abs(offset) - kPi) > 1e-9) {
          EXPECT_EQ(s.branch.shoulder_left, offset > 0) << name << " trial " << t;
        }
        EXPECT_EQ(s.branch.wrist_flip, s.q[4] < 0) << name << " trial " << t;
        ++checked;
        up += s.branch.elbow_up;
        left += s.branch.shoulder_left;
      }
    }
    EXPECT_GT(checked, 10000) << name;
    EXPECT_GT(up, checked / 4) << name;  // both labels occur
    EXPECT_LT(up, 3 * checked / 4) << name;
    EXPECT_GT(left, checked / 4) << name;
    EXPECT_LT(left, 3 * checked / 4) << name;
  }
}

TEST(InverseKinematics, SeedSortsByDistanceAndChoosesEquivalentsInsideLimits) {
  const RobotModel& ur5 = robot_model("ur5");
  Joints q;
  q << 4.0, -1.2, 1.1, -1.5, -1.4, 5.5;  // q1 and q6 beyond π: the seed picks these equivalents
  IkOptions options;
  options.seed = q;
  const IkResult ik = inverse_kinematics(ur5, forward_kinematics(ur5, q), options);
  ASSERT_GE(ik.count, 2);
  EXPECT_LT((ik.solutions[0].q - q).norm(), 1e-9);
  for (int i = 1; i < ik.count; ++i)
    EXPECT_LE(ik.solutions[i - 1].distance, ik.solutions[i].distance);
  for (const auto& s : ik) EXPECT_TRUE(s.within_limits);
}

TEST(InverseKinematics, UnreachablePosesSayWhy) {
  const RobotModel& ur5 = robot_model("ur5");
  Pose far;
  far.p = Vec3(1.5, 0.2, 0.4);
  far.R = rotation_from_rpy(Vec3(kPi, 0, 0));
  const IkResult a = inverse_kinematics(ur5, far);
  EXPECT_EQ(a.status, IkStatus::Unreachable);
  EXPECT_EQ(a.count, 0);
  EXPECT_NE(a.reason.find("out of reach by"), std::string::npos) << a.reason;
  EXPECT_GT(a.excess_m, 0.4);

  Pose inside;  // the wrist centre on the base axis
  inside.p = Vec3(0.0, 0.0, 0.5 + ur5.d[5]);
  inside.R = rotation_from_rpy(Vec3(kPi, 0, 0));
  const IkResult b = inverse_kinematics(ur5, inside);
  EXPECT_EQ(b.status, IkStatus::Unreachable);
  EXPECT_NE(b.reason.find("shoulder cylinder"), std::string::npos) << b.reason;
  EXPECT_NEAR(b.excess_m, ur5.d[3], 1e-12);
}

TEST(InverseKinematics, WristSingularPoseTakesQ6FromTheSeed) {
  const RobotModel& ur5 = robot_model("ur5");
  Joints q;
  q << 0.3, -1.0, 1.2, -0.7, 0.0, 0.4;  // q5 = 0: axes 4 and 6 line up
  IkOptions options;
  options.seed = q;
  const IkResult ik = inverse_kinematics(ur5, forward_kinematics(ur5, q), options);
  ASSERT_EQ(ik.status, IkStatus::Singular);
  EXPECT_NE(ik.reason.find("wrist singularity"), std::string::npos);
  const Pose target = forward_kinematics(ur5, q);
  bool seed_found = false;
  for (const auto& s : ik) {
    const Pose back = forward_kinematics(ur5, s.q);
    EXPECT_LT((back.p - target.p).norm(), 1e-9);
    EXPECT_LT(rotation_error(back.R, target.R), 1e-9);
    if (std::abs(s.q[4]) < 1e-12) {
      EXPECT_NEAR(s.q[5], q[5], 1e-12);
    }
    seed_found |= (s.q - q).norm() < 1e-9;
  }
  EXPECT_TRUE(seed_found);
}

TEST(Jacobian, AgreesWithCentralDifferencesOfForwardKinematics) {
  // central differences with h = 1e-6 rad: truncation error ~h² |FK'''| ~ 1e-12, round-off
  // ~1e-16/h = 1e-10; 1e-8 leaves margin for both
  const double h = 1e-6, tol = 1e-8;
  std::mt19937_64 rng(7);
  for (const std::string name : {"ur5", "ur10e"}) {
    const RobotModel& robot = robot_model(name);
    for (int t = 0; t < 200; ++t) {
      const Joints q = testing::random_joints(rng);
      const Jacobian J = geometric_jacobian(robot, q);
      const Pose t0 = forward_kinematics(robot, q);
      for (int j = 0; j < 6; ++j) {
        Joints qp = q, qm = q;
        qp[j] += h;
        qm[j] -= h;
        const Pose a = forward_kinematics(robot, qp), b = forward_kinematics(robot, qm);
        const Vec3 v = (a.p - b.p) / (2 * h);
        const Mat3 dR = (a.R - b.R) / (2 * h);
        const Mat3 W = dR * t0.R.transpose();  // skew(ω)
        const Vec3 w(W(2, 1), W(0, 2), W(1, 0));
        EXPECT_LT((J.block<3, 1>(0, j) - v).cwiseAbs().maxCoeff(), tol);
        EXPECT_LT((J.block<3, 1>(3, j) - w).cwiseAbs().maxCoeff(), tol);
      }
    }
  }
}

TEST(Singularities, AreClassifiedAndManipulabilityVanishesThere) {
  const RobotModel& ur5 = robot_model("ur5");
  Joints q;
  q << 0.2, -1.0, 1.0, -1.0, 1.0, 0.3;
  EXPECT_FALSE(classify_singularity(ur5, q).any());
  EXPECT_GT(manipulability(ur5, q), 1e-3);

  Joints wrist = q;
  wrist[4] = 0;
  EXPECT_TRUE(classify_singularity(ur5, wrist).wrist);
  EXPECT_LT(manipulability(ur5, wrist), 1e-12);

  Joints elbow = q;
  elbow[2] = 0;
  EXPECT_TRUE(classify_singularity(ur5, elbow).elbow);
  EXPECT_LT(manipulability(ur5, elbow), 1e-12);

  // shoulder: choose q4 so that a2 c2 + a3 c23 + d5 s234 = 0
  Joints shoulder = q;
  shoulder[2] = -1.196;  // makes a2 c2 + a3 c23 small enough for d5 s234 to cancel it
  const double c = ur5.a[1] * std::cos(q[1]) + ur5.a[2] * std::cos(q[1] + shoulder[2]);
  shoulder[3] = std::asin(-c / ur5.d[4]) - q[1] - shoulder[2];
  EXPECT_TRUE(classify_singularity(ur5, shoulder, 1e-9).shoulder);
  EXPECT_LT(manipulability(ur5, shoulder), 1e-12);
}

TEST(Angles, WrapAndEquivalents) {
  EXPECT_DOUBLE_EQ(wrap_angle(kPi), kPi);
  EXPECT_DOUBLE_EQ(wrap_angle(-kPi), kPi);
  EXPECT_NEAR(wrap_angle(3 * kPi / 2), -kPi / 2, 1e-15);
  EXPECT_NEAR(nearest_equivalent(-0.1, 6.0, -2 * kPi, 2 * kPi), -0.1 + 2 * kPi, 1e-15);
  // the nearest equivalent of 0.1 to 6.0 (6.38) lies outside the limits: 0.1 is the closest inside
  EXPECT_NEAR(nearest_equivalent(0.1, 6.0, -2 * kPi, 2 * kPi), 0.1, 1e-15);
  EXPECT_NEAR(nearest_equivalent(-0.1, 9.0, -2 * kPi, 2 * kPi), -0.1 + 2 * kPi, 1e-15);
  EXPECT_NEAR(nearest_equivalent(-3.0, -3.0, -kPi, kPi), -3.0, 1e-15);
}

TEST(Angles, FastPathsEqualTheirDefinitions) {
  // wrap_angle and nearest_equivalent skip std::remainder and the candidate loop near zero; the
  // results must be the definitions' to the bit
  const auto wrap_reference = [](double a) {
    double w = std::remainder(a, 2 * kPi);
    if (w <= -kPi) w += 2 * kPi;
    return w;
  };
  const auto nearest_reference = [](double value, double target, double lo, double hi) {
    const double k0 = std::round((target - value) / (2 * kPi));
    double best = value + k0 * 2 * kPi, best_gap = INFINITY;
    bool found = false;
    for (int dk = -2; dk <= 2; ++dk) {
      const double c = value + (k0 + dk) * (2 * kPi);
      if (c < lo || c > hi) continue;
      if (std::abs(c - target) < best_gap) best = c, best_gap = std::abs(c - target), found = true;
    }
    return found ? best : value + k0 * (2 * kPi);
  };
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-20 * kPi, 20 * kPi);
  for (double a : {0.0, -0.0, kPi, -kPi, 3 * kPi, -3 * kPi, 2 * kPi, -2 * kPi,
                   std::nextafter(kPi, 4.0), std::nextafter(-kPi, -4.0), 1e300, -1e300})
    EXPECT_EQ(std::bit_cast<std::uint64_t>(wrap_angle(a)),
              std::bit_cast<std::uint64_t>(wrap_reference(a)))
        << a;
  for (int t = 0; t < 200000; ++t) {
    const double a = u(rng), b = u(rng) / 4, c = u(rng) / 4;
    ASSERT_EQ(std::bit_cast<std::uint64_t>(wrap_angle(a)),
              std::bit_cast<std::uint64_t>(wrap_reference(a)))
        << a;
    for (const auto& [lo, hi] : {std::pair{-2 * kPi, 2 * kPi}, std::pair{-kPi, kPi},
                                 std::pair{-HUGE_VAL, HUGE_VAL}, std::pair{0.5, 2.0}})
      ASSERT_EQ(nearest_equivalent(b, c, lo, hi), nearest_reference(b, c, lo, hi))
          << b << " " << c << " [" << lo << ", " << hi << "]";
  }
}

TEST(Rotations, RotationVectorAndRpyRoundTrip) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int t = 0; t < 1000; ++t) {
    const Vec3 axis = Vec3(u(rng), u(rng), u(rng)).normalized();
    const double angle = kPi * (u(rng) + 1) / 2 * 0.999999;
    const Vec3 rv = axis * angle;
    EXPECT_LT((rotvec_from_rotation(rotation_from_rotvec(rv)) - rv).norm(), 1e-9);
    const Mat3 R = rotation_from_rotvec(rv);
    EXPECT_LT(rotation_error(rotation_from_rpy(rpy_from_rotation(R)), R), 1e-12);
  }
  // tool pointing down: rpy (π, 0, 0) is the rotation vector (π, 0, 0)
  EXPECT_LT((rotation_from_rotvec(Vec3(kPi, 0, 0)) - rotation_from_rpy(Vec3(kPi, 0, 0)))
                .cwiseAbs()
                .maxCoeff(),
            1e-15);
}

TEST(Frames, BaseLinkIsBaseTurnedByPiAboutZ) {
  const RobotModel& ur5 = robot_model("ur5");
  const Pose t = forward_kinematics(ur5, Joints::Zero());
  const Pose b = pose_in_frame(t, BaseFrame::BaseLink);
  EXPECT_NEAR(b.p.x(), 0.81725, 1e-15);
  EXPECT_NEAR(b.p.y(), 0.19145, 1e-15);
  const Pose back = pose_from_frame(b, BaseFrame::BaseLink);
  EXPECT_LT((back.p - t.p).norm(), 1e-15);
}

}  // namespace
}  // namespace urtrace
