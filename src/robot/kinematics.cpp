#include "urtrace/robot/kinematics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "urtrace/error.hpp"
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
  bool inside = true;
  for (int j = 0; j < 6; ++j) inside &= q[j] >= m.q_min[j] && q[j] <= m.q_max[j];
  return inside;
}

bool same_solution(const Joints& a, const Joints& b) {
  for (int j = 0; j < 6; ++j)
    if (std::abs(wrap_angle(a[j] - b[j])) > 1e-9) return false;
  return true;
}

// the least-bad failure over the branches, for the Unreachable message; the message is only
// written once no branch has solved (no string work on the way)
struct Failure {
  enum Kind { None, Wrist, Far, Near };
  Kind kind = None;
  double excess = INFINITY;
  double distance_m = 0;  // shoulder-wrist distance of a Far or Near branch
  void offer(Kind k, double e, double L = 0) {
    if (e < excess) kind = k, excess = e, distance_m = L;
  }
  std::string message(double a2, double a3) const;
};

std::string Failure::message(double a2, double a3) const {
  switch (kind) {
    case Wrist:
      return "the tool orientation cannot be reached: the flange lies " + format_number(excess) +
             " m too far along the shoulder axis for the wrist";
    case Far:
      return "out of reach by " + format_number(excess) + " m: the shoulder-wrist distance " +
             format_number(distance_m) +
             " m exceeds |a2| + |a3| = " + format_number(std::abs(a2) + std::abs(a3)) + " m";
    case Near:
      return "too close to the shoulder by " + format_number(excess) + " m";
    case None:
      break;
  }
  return "";
}

}  // namespace

double wrap_angle(double angle) {
  // within 3π of zero one exact subtraction (Sterbenz) gives what std::remainder gives
  if (angle > kPi) {
    if (angle <= 3 * kPi) return angle - kTwoPi;
  } else if (angle <= -kPi) {
    if (angle > -3 * kPi) {
      const double w = angle + kTwoPi;
      return w == 0 ? -0.0 : w;  // std::remainder keeps the sign of -2π
    }
  } else {
    return angle;  // also NaN
  }
  double w = std::remainder(angle, kTwoPi);  // [-π, π]
  if (w <= -kPi) w += kTwoPi;
  return w;
}

double nearest_equivalent(double value, double target, double lo, double hi) {
  const double k0 = std::round((target - value) / kTwoPi);
  double best = value + k0 * kTwoPi;
  // the nearest equivalent lies within π of the target; inside the limits and clear of the
  // half-way tie (every other equivalent is then farther than 2π - 3 > 3) it is the answer
  if (best >= lo && best <= hi && std::abs(best - target) < 3.0 && std::abs(k0) < 1e6) return best;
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

Joints default_seed(const Vec3& first_point) {
  Joints q;
  q << std::atan2(first_point.y(), first_point.x()) + std::numbers::pi, -std::numbers::pi / 2,
      std::numbers::pi / 2, -std::numbers::pi / 2, -std::numbers::pi / 2, 0.0;
  return q;
}

IkResult inverse_kinematics(const RobotModel& m, const Pose& pose, const IkOptions& options) {
  if (!pose.p.allFinite() || !pose.R.allFinite())
    throw_bad_setting("pose", "pose: every entry must be finite");
  if (options.seed)
    for (int j = 0; j < 6; ++j)
      if (!(std::abs((*options.seed)[j]) <= kMaxAngleRad))
        throw_bad_setting("seed", "seed: q" + std::to_string(j + 1) + " = " +
                                      format_number((*options.seed)[j]) + " rad lies beyond ±" +
                                      format_number(kMaxAngleRad) + " rad");
  // Closed form of reference/ur5.md §2 with the DH chain multiplied out by hand for the UR's
  // twists (α = π/2, 0, 0, π/2, -π/2, 0): per (q1, q5) branch one atan2 for q6, one for
  // q2 + q3 + q4, one acos for q3 and one atan2 per elbow for q2; every sine and cosine of an
  // intermediate angle comes from the quantities it was solved from, not from sin/cos calls.
  IkResult out;
  Failure failure;
  bool wrist_singular = false;
  const double d1 = m.d[0], a2 = m.a[1], a3 = m.a[2], d4 = m.d[3], d5 = m.d[4], d6 = m.d[5];
  const Mat3& R = pose.R;
  const Vec3& p = pose.p;
  const double nx = R(0, 0), ny = R(1, 0), nz = R(2, 0);  // x axis of the flange
  const double sx = R(0, 1), sy = R(1, 1), sz = R(2, 1);  // y axis
  const double ax = R(0, 2), ay = R(1, 2), az = R(2, 2);  // z axis (tool direction)

  // q1 from the wrist centre (frame-5 origin): it must lie outside the shoulder cylinder
  const double wx = p.x() - d6 * ax, wy = p.y() - d6 * ay, wz = p.z() - d6 * az;
  const double r2 = wx * wx + wy * wy;
  const double r = std::sqrt(r2);
  if (r < std::abs(d4) * (1 - kAcosSlack)) {
    out.excess_m = std::abs(d4) - r;
    out.reason = "inside the shoulder cylinder: the wrist centre is " + format_number(r) +
                 " m from the base axis, less than d4 = " + format_number(std::abs(d4)) + " m";
    return out;
  }
  const double phi = std::atan2(wy, wx);
  const double cos_psi = std::clamp(d4 / r, -1.0, 1.0);
  const double psi = std::acos(cos_psi);
  // q1 = φ ± ψ + π/2: cos q1 = -sin(φ ± ψ), sin q1 = cos(φ ± ψ)
  const double cos_phi = r > 0 ? wx / r : 1.0, sin_phi = r > 0 ? wy / r : 0.0;
  const double sin_psi = r > 0 ? std::sqrt(std::max(0.0, r2 - d4 * d4)) / r : 0.0;
  const double a2a3 = a2 * a3, a2sq_a3sq = a2 * a2 + a3 * a3;

  for (int s1 = 0; s1 < 2; ++s1) {
    const double sign1 = s1 == 0 ? 1.0 : -1.0;
    const double q1 = phi + sign1 * psi + kPi / 2;
    const double c1 = -(sin_phi * cos_psi + sign1 * cos_phi * sin_psi);
    const double sn1 = cos_phi * cos_psi - sign1 * sin_phi * sin_psi;

    // q5 from the flange position along the shoulder axis
    const double arg5 = (p.x() * sn1 - p.y() * c1 - d4) / d6;
    if (std::abs(arg5) > 1 + kAcosSlack) {
      failure.offer(Failure::Wrist, (std::abs(arg5) - 1) * std::abs(d6));
      continue;
    }
    // z6 in frame 1 is (-s5·c234, -s5·s234, c5); its z1 component equals arg5 by the choice of
    // q1, and its length across z1 gives |sin q5| to full precision near the wrist singularity,
    // where acos(arg5) would leave a round-off |sin q5| of ~1e-8 and a spurious q6
    const double c5 = std::clamp(sn1 * ax - c1 * ay, -1.0, 1.0);
    const double zx = c1 * ax + sn1 * ay;
    const double abs_sin5 = std::sqrt(zx * zx + az * az);
    const double acos5 = std::atan2(abs_sin5, c5);
    // the flange axes in frame-1 coordinates that q6 is read from
    const double u6 = -sx * sn1 + sy * c1, v6 = nx * sn1 - ny * c1;
    for (int s5 = 0; s5 < 2; ++s5) {
      if (s5 == 1 && abs_sin5 == 0) continue;  // both q5 branches coincide
      const double q5 = s5 == 0 ? acos5 : -acos5;
      const double sin5 = s5 == 0 ? abs_sin5 : -abs_sin5;

      // q6 from the x/y axes of T60; free at the wrist singularity
      double q6, c6, s6;
      if (std::abs(sin5) < options.singular_tolerance) {
        wrist_singular = true;
        q6 = options.seed ? (*options.seed)[5] : 0.0;
        c6 = std::cos(q6);
        s6 = std::sin(q6);
      } else {
        q6 = std::atan2(u6 / sin5, v6 / sin5);
        const double h = std::sqrt(u6 * u6 + v6 * v6);  // |sin q5| up to round-off
        if (h > 0) {
          const double k = (sin5 > 0 ? 1.0 : -1.0) / h;
          c6 = v6 * k;
          s6 = u6 * k;
        } else {
          c6 = std::cos(q6);
          s6 = std::sin(q6);
        }
      }

      // frame-4 origin: the wrist centre moved back by d5 along z4 = -(s6·x6 + c6·y6)
      const double ox = wx + d5 * (s6 * nx + c6 * sx);
      const double oy = wy + d5 * (s6 * ny + c6 * sy);
      const double oz = wz + d5 * (s6 * nz + c6 * sz);
      // x4 = c5·(c6·x6 - s6·y6) - s5·z6; q2 + q3 + q4 is its angle in the x-y plane of frame 1
      const double x4x = c5 * (c6 * nx - s6 * sx) - sin5 * ax;
      const double x4y = c5 * (c6 * ny - s6 * sy) - sin5 * ay;
      const double x4z = c5 * (c6 * nz - s6 * sz) - sin5 * az;
      const double q234 = std::atan2(x4z, c1 * x4x + sn1 * x4y);

      // the planar 2R problem for q2, q3 in the x-y plane of frame 1
      const double x = c1 * ox + sn1 * oy, y = oz - d1;
      const double L2 = x * x + y * y;
      const double c3 = (L2 - a2sq_a3sq) / (2 * a2a3);
      if (std::abs(c3) > 1 + kAcosSlack) {
        const double L = std::sqrt(L2);
        if (c3 > 0)
          failure.offer(Failure::Far, L - (std::abs(a2) + std::abs(a3)), L);
        else
          failure.offer(Failure::Near, std::abs(std::abs(a2) - std::abs(a3)) - L, L);
        continue;
      }
      const double c3c = std::clamp(c3, -1.0, 1.0);
      const double acos3 = std::acos(c3c);
      const double abs_sin3 = std::sqrt((1 - c3c) * (1 + c3c));
      const double k2 = a2 + a3 * c3c;
      // the elbow lies above the shoulder-wrist line when -a2·a3·x·sin q3 > 0 (frame 1's y axis
      // is the base's z); with the arm vertical (x ≈ 0) fall back on the sign of q3
      const bool vertical = std::abs(x) < 1e-9 * std::sqrt(L2);
      for (int s3 = 0; s3 < 2; ++s3) {
        const double q3 = s3 == 0 ? acos3 : -acos3;
        const double sin3 = s3 == 0 ? abs_sin3 : -abs_sin3;
        // q2 = atan2(y, x) - atan2(a3·s3, a2 + a3·c3), as one atan2 of the rotated vector
        const double b = a3 * sin3;
        const double q2 = std::atan2(k2 * y - b * x, k2 * x + b * y);

        Joints q;
        q << wrap_angle(q1), wrap_angle(q2), wrap_angle(q3), wrap_angle(q234 - q2 - q3),
            wrap_angle(q5), wrap_angle(q6);
        bool duplicate = false;
        for (int k = 0; k < out.count && !duplicate; ++k)
          duplicate = same_solution(out.solutions[k].q, q);
        if (duplicate) continue;

        IkSolution& sol = out.solutions[out.count++];
        sol.branch.shoulder_left = s1 == 0;
        sol.branch.wrist_flip = q5 < 0;
        sol.branch.elbow_up = vertical ? q[2] < 0 : -a2a3 * x * sin3 > 0;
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
    out.reason = failure.message(a2, a3);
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
