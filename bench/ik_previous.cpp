// The inverse kinematics urtrace shipped before the closed-form rewrite (commit 4c09cae), kept
// here unchanged as the same-run baseline of bench_kinematics.cpp and as a second opinion on the
// branch labels. It composes Eigen DH transforms per branch and labels the elbow from three link
// frames. Not part of the library.

#include "ik_previous.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

#include "urtrace/io/format.hpp"

namespace urtrace::bench {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2 * std::numbers::pi;
constexpr double kAcosSlack = 1e-12;

// the library's wrap_angle as it was (std::remainder on every call)
double wrap_angle(double angle) {
  double w = std::remainder(angle, kTwoPi);
  if (w <= -kPi) w += kTwoPi;
  return w;
}

Pose compose(const Pose& a, const Pose& b) {
  return {a.R * b.p + a.p, a.R * b.R};
}
Pose inverse(const Pose& a) {
  return {-a.R.transpose() * a.p, a.R.transpose()};
}

// standard DH transform Rz(theta) Tz(d) Tx(a) Rx(alpha)
Pose dh(double theta, double d, double a, double alpha) {
  const double ct = std::cos(theta), st = std::sin(theta);
  const double ca = std::cos(alpha), sa = std::sin(alpha);
  Pose t;
  t.R << ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0, sa, ca;
  t.p << a * ct, a * st, d;
  return t;
}

Pose dh_joint(const RobotModel& m, int i, double theta) {
  return dh(theta, m.d[i], m.a[i], m.alpha[i]);
}

bool inside_limits(const RobotModel& m, const Joints& q) {
  return ((q.array() >= m.q_min.array()) && (q.array() <= m.q_max.array())).all();
}

bool same_solution(const Joints& a, const Joints& b) {
  for (int j = 0; j < 6; ++j)
    if (std::abs(wrap_angle(a[j] - b[j])) > 1e-9) return false;
  return true;
}

bool elbow_is_up(const RobotModel& m, const Joints& q) {
  // shoulder, elbow and wrist: the origins of DH frames 1, 2, 3
  const Pose f1 = dh_joint(m, 0, q[0]);
  const Pose f2 = compose(f1, dh_joint(m, 1, q[1]));
  const Pose f3 = compose(f2, dh_joint(m, 2, q[2]));
  const Vec3 s = f1.p, e = f2.p, w = f3.p;
  const Vec3 dir = (w - s).normalized();
  const Vec3 up = Vec3::UnitZ() - Vec3::UnitZ().dot(dir) * dir;
  if (up.norm() < 1e-9) return q[2] < 0;  // arm vertical: fall back on the sign of q3
  return (e - s).dot(up) > 0;
}

// tracks the least-bad failure over the branches, for the Unreachable message
struct Failure {
  double excess = INFINITY;
  std::string reason;
  void offer(double e, std::string r) {
    if (e < excess) excess = e, reason = std::move(r);
  }
};

}  // namespace

IkResult previous_inverse_kinematics(const RobotModel& m, const Pose& pose,
                                     const IkOptions& options) {
  IkResult out;
  Failure failure;
  bool wrist_singular = false;
  const double a2 = m.a[1], a3 = m.a[2], d4 = m.d[3], d6 = m.d[5];
  const Mat3& R = pose.R;
  const Vec3& p = pose.p;

  // q1 from the wrist centre (frame-5 origin): it must lie outside the shoulder cylinder
  const Vec3 p05 = p - d6 * R.col(2);
  const double r = std::hypot(p05.x(), p05.y());
  if (r < std::abs(d4) * (1 - kAcosSlack)) {
    out.excess_m = std::abs(d4) - r;
    out.reason = "inside the shoulder cylinder: the wrist centre is " + format_number(r) +
                 " m from the base axis, less than d4 = " + format_number(std::abs(d4)) + " m";
    return out;
  }
  const double phi = std::atan2(p05.y(), p05.x());
  const double psi = std::acos(std::clamp(d4 / r, -1.0, 1.0));

  for (int s1 = 0; s1 < 2; ++s1) {
    const double q1 = phi + (s1 == 0 ? psi : -psi) + kPi / 2;
    const double c1 = std::cos(q1), sn1 = std::sin(q1);

    // q5 from the flange position along the shoulder axis
    const double arg5 = (p.x() * sn1 - p.y() * c1 - d4) / d6;
    if (std::abs(arg5) > 1 + kAcosSlack) {
      failure.offer((std::abs(arg5) - 1) * std::abs(d6),
                    "the tool orientation cannot be reached: the flange lies " +
                        format_number((std::abs(arg5) - 1) * std::abs(d6)) +
                        " m too far along the shoulder axis for the wrist");
      continue;
    }
    const double acos5 = std::acos(std::clamp(arg5, -1.0, 1.0));
    for (int s5 = 0; s5 < 2; ++s5) {
      if (s5 == 1 && acos5 == 0) continue;  // both q5 branches coincide
      const double q5 = s5 == 0 ? acos5 : -acos5;
      const double sin5 = std::sin(q5);

      // q6 from the x/y axes of T60; free at the wrist singularity
      double q6;
      if (std::abs(sin5) < options.singular_tolerance) {
        wrist_singular = true;
        q6 = options.seed ? (*options.seed)[5] : 0.0;
      } else {
        q6 = std::atan2((-R(0, 1) * sn1 + R(1, 1) * c1) / sin5,
                        (R(0, 0) * sn1 - R(1, 0) * c1) / sin5);
      }

      // the planar 2R problem for q2, q3 in the x-y plane of frame 1
      const Pose t06{p, R};
      const Pose t14 = compose(compose(inverse(dh_joint(m, 0, q1)), t06),
                               inverse(compose(dh_joint(m, 4, q5), dh_joint(m, 5, q6))));
      const double x = t14.p.x(), y = t14.p.y();
      const double L2 = x * x + y * y;
      const double c3 = (L2 - a2 * a2 - a3 * a3) / (2 * a2 * a3);
      if (std::abs(c3) > 1 + kAcosSlack) {
        const double L = std::sqrt(L2);
        if (c3 > 0)
          failure.offer(
              L - (std::abs(a2) + std::abs(a3)),
              "out of reach by " + format_number(L - (std::abs(a2) + std::abs(a3))) +
                  " m: the shoulder-wrist distance " + format_number(L) +
                  " m exceeds |a2| + |a3| = " + format_number(std::abs(a2) + std::abs(a3)) + " m");
        else
          failure.offer(std::abs(std::abs(a2) - std::abs(a3)) - L,
                        "too close to the shoulder by " +
                            format_number(std::abs(std::abs(a2) - std::abs(a3)) - L) + " m");
        continue;
      }
      const double acos3 = std::acos(std::clamp(c3, -1.0, 1.0));
      for (int s3 = 0; s3 < 2; ++s3) {
        const double q3 = s3 == 0 ? acos3 : -acos3;
        const double q2 = std::atan2(y, x) - std::atan2(a3 * std::sin(q3), a2 + a3 * std::cos(q3));
        const Pose t34 = compose(inverse(compose(dh_joint(m, 1, q2), dh_joint(m, 2, q3))), t14);
        const double q4 = std::atan2(t34.R(1, 0), t34.R(0, 0));

        Joints q;
        q << q1, q2, q3, q4, q5, q6;
        for (int j = 0; j < 6; ++j) q[j] = wrap_angle(q[j]);
        bool duplicate = false;
        for (int k = 0; k < out.count; ++k) duplicate |= same_solution(out.solutions[k].q, q);
        if (duplicate) continue;

        IkSolution& sol = out.solutions[out.count++];
        sol.branch.shoulder_left = s1 == 0;
        sol.branch.wrist_flip = q5 < 0;
        sol.branch.elbow_up = elbow_is_up(m, q);
        if (options.seed) {
          for (int j = 0; j < 6; ++j)
            q[j] = options.equivalents_inside_limits
                       ? nearest_equivalent(q[j], (*options.seed)[j], m.q_min[j], m.q_max[j])
                       : nearest_equivalent(q[j], (*options.seed)[j], -INFINITY, INFINITY);
          sol.distance = (q - *options.seed).norm();
        }
        sol.q = q;
        sol.within_limits = inside_limits(m, q);
      }
    }
  }

  if (out.count == 0) {
    out.status = IkStatus::Unreachable;
    out.excess_m = failure.excess;
    out.reason = failure.reason;
    return out;
  }
  if (options.seed)
    std::sort(out.solutions.begin(), out.solutions.begin() + out.count,
              [](const IkSolution& a, const IkSolution& b) { return a.distance < b.distance; });
  out.status = wrist_singular ? IkStatus::Singular : IkStatus::Solved;
  if (wrist_singular)
    out.reason = "wrist singularity (q5 = 0 or π): q6 is free and was taken from " +
                 std::string(options.seed ? "the seed" : "0");
  return out;
}

}  // namespace urtrace::bench
