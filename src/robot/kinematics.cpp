#include "urtrace/robot/kinematics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "urtrace/io/format.hpp"

namespace urtrace {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2 * std::numbers::pi;
// slack on the arguments of acos before a branch counts as unreachable (round-off only)
constexpr double kAcosSlack = 1e-12;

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

double wrap_angle(double angle) {
  double w = std::remainder(angle, kTwoPi);  // [-π, π]
  if (w <= -kPi) w += kTwoPi;
  return w;
}

double nearest_equivalent(double value, double target, double lo, double hi) {
  const double k0 = std::round((target - value) / kTwoPi);
  double best = value + k0 * kTwoPi;
  double best_gap = INFINITY;
  bool found = false;
  for (int dk = -2; dk <= 2; ++dk) {
    const double c = value + (k0 + dk) * kTwoPi;
    if (c < lo || c > hi) continue;
    const double gap = std::abs(c - target);
    if (gap < best_gap) best = c, best_gap = gap, found = true;
  }
  return found ? best : value + k0 * kTwoPi;
}

std::array<Pose, 7> link_frames(const RobotModel& model, const Joints& q) {
  std::array<Pose, 7> f;
  for (int i = 0; i < 6; ++i) f[i + 1] = compose(f[i], dh_joint(model, i, q[i]));
  return f;
}

void capsule_segment(const RobotModel& model, const std::array<Pose, 7>& f, const Joints& q, int b,
                     Vec3& from, Vec3& to) {
  const double cq = std::cos(q[b]), sq = std::sin(q[b]);
  Mat3 rz;
  rz << cq, -sq, 0, sq, cq, 0, 0, 0, 1;
  const Mat3 R = f[b].R * rz;
  from = f[b].p + R * model.capsules[b].from_m;
  to = f[b].p + R * model.capsules[b].to_m;
}

Pose forward_kinematics(const RobotModel& model, const Joints& q) {
  Pose t;
  for (int i = 0; i < 6; ++i) t = compose(t, dh_joint(model, i, q[i]));
  return t;
}

Jacobian geometric_jacobian(const RobotModel& model, const Joints& q) {
  const auto f = link_frames(model, q);
  Jacobian J;
  for (int i = 0; i < 6; ++i) {
    const Vec3 z = f[i].R.col(2);
    J.block<3, 1>(0, i) = z.cross(f[6].p - f[i].p);
    J.block<3, 1>(3, i) = z;
  }
  return J;
}

double manipulability(const RobotModel& model, const Joints& q) {
  return std::abs(geometric_jacobian(model, q).determinant());
}

Singularity classify_singularity(const RobotModel& m, const Joints& q, double tolerance) {
  Singularity s;
  s.sin_q5 = std::sin(q[4]);
  s.sin_q3 = std::sin(q[2]);
  s.shoulder_m = m.a[1] * std::cos(q[1]) + m.a[2] * std::cos(q[1] + q[2]) +
                 m.d[4] * std::sin(q[1] + q[2] + q[3]);
  s.wrist = std::abs(s.sin_q5) < tolerance;
  s.elbow = std::abs(s.sin_q3) < tolerance;
  s.shoulder = std::abs(s.shoulder_m) < tolerance;
  return s;
}

const char* to_string(IkStatus status) {
  switch (status) {
    case IkStatus::Solved:
      return "solved";
    case IkStatus::Singular:
      return "singular";
    case IkStatus::Unreachable:
      return "unreachable";
  }
  return "unknown";
}

std::string IkBranch::label() const {
  return std::string("shoulder-") + (shoulder_left ? "left" : "right") + "/elbow-" +
         (elbow_up ? "up" : "down") + "/wrist-" + (wrist_flip ? "flip" : "noflip");
}

IkResult inverse_kinematics(const RobotModel& m, const Pose& pose, const IkOptions& options) {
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

Mat3 rotation_from_rotvec(const Vec3& rotvec) {
  const double angle = rotvec.norm();
  if (angle < 1e-300) return Mat3::Identity();
  return Eigen::AngleAxisd(angle, rotvec / angle).toRotationMatrix();
}

Vec3 rotvec_from_rotation(const Mat3& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

Mat3 rotation_from_rpy(const Vec3& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Vec3::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Vec3::UnitX()))
      .toRotationMatrix();
}

Vec3 rpy_from_rotation(const Mat3& R) {
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  if (std::abs(R(2, 0)) > 1 - 1e-12)  // gimbal lock: put all of the yaw-roll freedom in yaw
    return {0.0, pitch, std::atan2(-R(0, 1), R(1, 1))};
  return {std::atan2(R(2, 1), R(2, 2)), pitch, std::atan2(R(1, 0), R(0, 0))};
}

Pose pose_in_frame(const Pose& base_pose, BaseFrame frame) {
  if (frame == BaseFrame::Base) return base_pose;
  const Mat3 Rz = Eigen::Vector3d(-1, -1, 1).asDiagonal();  // base_link = Rz(π) · base
  return {Rz * base_pose.p, Rz * base_pose.R};
}

Pose pose_from_frame(const Pose& frame_pose, BaseFrame frame) {
  return pose_in_frame(frame_pose, frame);  // Rz(π) is its own inverse
}

}  // namespace urtrace
