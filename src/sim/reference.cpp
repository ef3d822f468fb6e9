#include "urtrace/sim/reference.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>

#include <Eigen/LU>

#include "urtrace/error.hpp"
#include "urtrace/io/format.hpp"
#include "urtrace/robot/mjcf.hpp"

namespace urtrace {
namespace {

constexpr double kTwoPi = 2 * std::numbers::pi;
// a per-sample change larger than this is a jump between IK branches, not motion [rad]
constexpr double kBranchJump = 0.1;

std::string at_time(double t) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "t = %.3f s", t);
  return buf;
}

std::string num(double v) {
  return format_number(v, 4);
}

}  // namespace

void fill_inverse_dynamics(const mjModel& plant, Reference& ref) {
  const MjDataPtr scratch = make_data(plant);
  mjData& d = *scratch;
  const int n = ref.samples();
  ref.inverse_dynamics.resize(n);
  for (int k = 0; k < n; ++k) {
    // the last sample is held once the reference ends: at rest, the gravity torque
    const Joints ddq = n < 3 || k == n - 1 ? Joints::Zero()
                       : k == 0            ? Joints((ref.dq[1] - ref.dq[0]) / ref.dt_s)
                                : Joints((ref.dq[k + 1] - ref.dq[k - 1]) / (2 * ref.dt_s));
    for (int j = 0; j < 6; ++j)
      d.qpos[j] = ref.q[k][j], d.qvel[j] = ref.dq[k][j], d.qacc[j] = ddq[j], d.ctrl[j] = 0;
    mj_inverse(&plant, &d);
    for (int j = 0; j < 6; ++j) ref.inverse_dynamics[k][j] = d.qfrc_inverse[j];
  }
}

Joints gravity_torque(const mjModel& plant, mjData& d, const Joints& q) {
  for (int j = 0; j < 6; ++j) d.qpos[j] = q[j], d.qvel[j] = 0, d.ctrl[j] = 0;
  mj_forward(&plant, &d);
  Joints g;
  for (int j = 0; j < 6; ++j) g[j] = d.qfrc_bias[j];
  return g;
}

void ContourReferenceSpec::validate() const {
  if (!contour) throw_bad_setting("contour", "contour: no contour given");
  if (timing && std::abs(timing->duration_s() - duration_s) > 1e-9 * duration_s)
    throw_bad_setting("duration_s", "duration_s: " + num(duration_s) +
                                        " s is not the timing law's duration (" +
                                        num(timing->duration_s()) + " s)");
  if (!(dt_s > 0 && dt_s <= 0.1))
    throw_bad_setting("dt_s", "dt_s must lie in (0, 0.1] s, got " + num(dt_s));
  if (!(duration_s > 0 && std::isfinite(duration_s)))
    throw_bad_setting("duration_s",
                      "duration_s must be positive and finite, got " + num(duration_s));
  if (duration_s < dt_s)
    throw_bad_setting("duration_s", "duration_s: " + num(duration_s) +
                                        " s is shorter than one control period (" + num(dt_s) +
                                        " s): a contour needs two samples at least");
  if (duration_s / dt_s + 1 > double(kMaxSamples))
    throw_bad_setting("duration_s", "duration_s: " + num(duration_s) + " s at " + num(1 / dt_s) +
                                        " Hz is more than " + std::to_string(kMaxSamples) +
                                        " samples (ten minutes at 1 kHz), the most urtrace holds");
  if (master != kAutoMaster && (master < 0 || master > 5))
    throw_bad_setting("master",
                      "master must be a joint 0-5 or kAutoMaster, got " + std::to_string(master));
}

PathDerivatives contour_path_derivatives(const RobotModel& robot, const Contour& contour,
                                         const Mat3& tool_rotation,
                                         const std::optional<Joints>& start_q, double max_cell_m) {
  if (!(max_cell_m > 0))
    throw_bad_setting("max_cell_m", "max_cell_m must be positive, got " + num(max_cell_m));
  PathDerivatives path;
  const std::vector<double> breaks = contour.breaks_m();
  for (std::size_t i = 0; i + 1 < breaks.size(); ++i) {
    const double a = breaks[i], b = breaks[i + 1];
    const double kappa = contour.curvature_at((a + b) / 2).norm();
    const double cell = kappa > 0 ? std::min(max_cell_m, 0.05 / kappa) : max_cell_m;
    const int m = std::max(1, static_cast<int>(std::ceil((b - a) / cell - 1e-9)));
    for (int c = 0; c < m; ++c) path.s_m.push_back(a + (b - a) * c / m);
  }
  path.s_m.push_back(contour.length_m());

  // q' and q'' at arc length s on the piece holding s_eval (s itself, or just inside the cell)
  constexpr double kH = 1e-5;  // the step of J̇'s central difference along q' [m of path]
  auto derivatives = [&](const Joints& q, double s_eval, Joints& dq, Joints& ddq) {
    const auto lu = geometric_jacobian(robot, q).partialPivLu();
    Eigen::Matrix<double, 6, 1> twist;
    twist << contour.tangent_at(s_eval), Vec3::Zero();
    dq = lu.solve(twist);
    const Eigen::Matrix<double, 6, 6> dJ =
        (geometric_jacobian(robot, q + kH * dq) - geometric_jacobian(robot, q - kH * dq)) /
        (2 * kH);
    Eigen::Matrix<double, 6, 1> rhs;
    rhs << contour.curvature_at(s_eval), Vec3::Zero();
    ddq = lu.solve(rhs - dJ * dq);
  };

  const std::size_t n = path.s_m.size();
  std::vector<Joints> q(n);
  Joints previous = start_q.value_or(default_seed(contour.point_at(0)));
  for (std::size_t k = 0; k < n; ++k) {
    Pose target;
    target.p = contour.point_at(path.s_m[k]);
    target.R = tool_rotation;
    IkOptions options;
    options.seed = previous;
    options.equivalents_inside_limits = k == 0 && start_q.has_value();
    const IkResult ik = inverse_kinematics(robot, target, options);
    if (ik.status == IkStatus::Unreachable)
      throw_infeasible("contour point " + format_point(target.p) + " at arc length " +
                       num(path.s_m[k]) + " m is unreachable: " + ik.reason);
    q[k] = ik.solutions[0].q;
    if (k > 0) {
      const Joints step = (q[k] - previous).cwiseAbs();
      Eigen::Index worst;
      if (step.maxCoeff(&worst) > kBranchJump)
        throw_infeasible("the IK branch is lost at arc length " + num(path.s_m[k]) + " m near " +
                         format_point(target.p) + ": joint " + std::to_string(worst + 1) +
                         " would jump by " + num(step[worst]) + " rad between grid points");
    }
    previous = q[k];
    path.point_m.push_back(target.p);
  }
  // a cell's start is evaluated where it is (the piece starting there); its end, where a piece
  // ends there, just before it, on the cell's own piece
  const double eps = 1e-12 * std::max(1.0, contour.length_m());
  path.dq_begin.resize(n - 1), path.dq_end.resize(n - 1);
  path.ddq_begin.resize(n - 1), path.ddq_end.resize(n - 1);
  for (std::size_t k = 0, next_break = 1; k + 1 < n; ++k) {
    while (next_break + 1 < breaks.size() && breaks[next_break] <= path.s_m[k]) ++next_break;
    const bool at_break = path.s_m[k + 1] >= breaks[next_break];
    const double end = at_break
                           ? path.s_m[k + 1] - std::min(eps, (path.s_m[k + 1] - path.s_m[k]) / 4)
                           : path.s_m[k + 1];
    derivatives(q[k], path.s_m[k], path.dq_begin[k], path.ddq_begin[k]);
    derivatives(q[k + 1], end, path.dq_end[k], path.ddq_end[k]);
  }
  return path;
}

Reference make_contour_reference(const RobotModel& robot, const mjModel& plant,
                                 const ContourReferenceSpec& spec) {
  spec.validate();
  const Contour& contour = *spec.contour;
  const QuinticTiming quintic{contour.length_m(), spec.duration_s};
  const TabulatedTiming* tabulated = spec.timing;
  auto s_of = [&](double t) { return tabulated ? tabulated->s(t) : quintic.s(t); };
  auto s_dot_of = [&](double t) { return tabulated ? tabulated->s_dot(t) : quintic.s_dot(t); };
  const int n = static_cast<int>(std::llround(spec.duration_s / spec.dt_s)) + 1;
  Reference ref;
  ref.dt_s = spec.dt_s;
  ref.q.resize(n);
  ref.dq.resize(n);
  ref.gravity.resize(n);
  ref.x.resize(n);
  std::vector<Joints> dq_ds(n);

  // IK at every sample, each time the solution nearest the previous one
  Joints previous = spec.start_q.value_or(default_seed(contour.point_at(0)));
  for (int k = 0; k < n; ++k) {
    const double t = k * spec.dt_s;
    const double s = s_of(t);
    Pose target;
    target.p = contour.point_at(s);
    target.R = spec.tool_rotation;
    IkOptions options;
    options.seed = previous;
    // continuity first: the limits are checked once the whole path is centred
    options.equivalents_inside_limits = k == 0 && spec.start_q.has_value();
    const IkResult ik = inverse_kinematics(robot, target, options);
    if (ik.status == IkStatus::Unreachable)
      throw_infeasible("contour point " + format_point(target.p) + " at " + at_time(t) +
                       " is unreachable: " + ik.reason);
    const Joints q = ik.solutions[0].q;
    if (k > 0) {
      const Joints step = (q - previous).cwiseAbs();
      Eigen::Index worst;
      if (step.maxCoeff(&worst) > kBranchJump)
        throw_infeasible("the IK branch is lost at " + at_time(t) + " near " +
                         format_point(target.p) + ": joint " + std::to_string(worst + 1) +
                         " would jump by " + num(step[worst]) + " rad in one sample");
    }
    ref.q[k] = q;
    ref.x[k] = target.p;
    // dq/ds = J⁻¹ (dx/ds, 0): the orientation is constant along the contour
    Eigen::Matrix<double, 6, 1> twist;
    twist << contour.tangent_at(s), Vec3::Zero();
    dq_ds[k] = geometric_jacobian(robot, q).partialPivLu().solve(twist);
    ref.dq[k] = dq_ds[k] * s_dot_of(t);
    previous = q;
  }

  // centre each joint's path inside its limits unless the user fixed the start
  for (int j = 0; j < 6; ++j) {
    double lo = INFINITY, hi = -INFINITY;
    for (const auto& q : ref.q) lo = std::min(lo, q[j]), hi = std::max(hi, q[j]);
    double shift = 0;
    if (!spec.start_q) {
      const double mid = (lo + hi) / 2;
      const double centre = (robot.q_min[j] + robot.q_max[j]) / 2;
      shift = std::round((centre - mid) / kTwoPi) * kTwoPi;
      for (auto& q : ref.q) q[j] += shift;
    }
    for (int k = 0; k < n; ++k) {
      const double v = ref.q[k][j];
      if (v < robot.q_min[j] - 1e-12 || v > robot.q_max[j] + 1e-12)
        throw_infeasible("joint " + std::to_string(j + 1) + " leaves its limits [" +
                         num(robot.q_min[j]) + ", " + num(robot.q_max[j]) + "] rad at " +
                         at_time(k * spec.dt_s) + " (" + num(v) + " rad) near " +
                         format_point(ref.x[k]));
      if (std::abs(ref.dq[k][j]) > robot.speed_max[j])
        throw_infeasible("the reference exceeds joint " + std::to_string(j + 1) +
                         "'s speed limit of " + num(robot.speed_max[j]) + " rad/s at " +
                         at_time(k * spec.dt_s) + " (" + num(std::abs(ref.dq[k][j])) +
                         " rad/s) near " + format_point(ref.x[k]) +
                         ": lengthen the duration or move the contour");
    }
  }

  // the master-parameterised form: the same samples, with the path's tangent dq/ds
  const MjDataPtr scratch = make_data(plant);
  for (int k = 0; k < n; ++k) ref.gravity[k] = gravity_torque(plant, *scratch, ref.q[k]);
  fill_inverse_dynamics(plant, ref);
  ref.path_q = ref.q;
  ref.path_tangent = dq_ds;
  ref.path_gravity = ref.gravity;
  ref.path_inverse_dynamics = ref.inverse_dynamics;
  choose_master_segments(ref, spec.master);
  return ref;
}

namespace {

// a master whose tangent component is below this fraction of the largest one hands over to the
// largest: the slaves' dq_s/dq_m then stays below its inverse, so a small error of the measured
// master cannot become a large one of the slave references
constexpr double kHandOver = 0.5;
// segments shorter than this leave the controller no time to settle on a master [s]
constexpr double kMinSegmentS = 0.01;
// nodes whose master value progresses less than this from the previous node are dropped: the
// quintic start of a long contour moves the joints by less than an ulp per sample [rad]
constexpr double kNodeProgress = 1e-9;

// the joint with the largest |v|; ties, within a relative 1e-9 (the IK's round-off, as between
// the base and wrist 3 of a tool held level), go to the lower joint
int largest(const Joints& v) {
  const double top = v.cwiseAbs().maxCoeff();
  int j = 0;
  while (std::abs(v[j]) < (1 - 1e-9) * top) ++j;
  return j;
}

// the first sample from which joint j's tangent no longer keeps the sign it starts with (n if
// it keeps it throughout)
int first_reversal(const std::vector<Joints>& T, int j) {
  const double sign = T.front()[j] >= 0 ? 1 : -1;
  int k = 0;
  while (k < int(T.size()) && sign * T[k][j] > 1e-9 * T[k].cwiseAbs().maxCoeff()) ++k;
  return k;
}

}  // namespace

void choose_master_segments(Reference& ref, int master) {
  ref.segments.clear();
  ref.position_domain_error.clear();
  const auto& T = ref.path_tangent;
  const int n = static_cast<int>(T.size());
  if (n < 2) {
    ref.position_domain_error = "the reference has a single sample";
    return;
  }

  // sample ranges [first, last] and their master
  struct Span {
    int master, first, last;
  };
  std::vector<Span> spans;
  if (master != kAutoMaster) {
    const int k = first_reversal(T, master);
    if (k < n) {
      ref.position_domain_error =
          "position-domain control needs a strictly monotonic master, but joint " +
          std::to_string(master + 1) + " (q" + std::to_string(master + 1) + " = " +
          num(ref.path_q[k][master]) + " rad) stops or reverses at " + at_time(k * ref.dt_s) +
          " near " + format_point(ref.x[k]) +
          ": set master_joint = \"auto\" (--master auto) to let urtrace choose the master and "
          "switch it where it reverses";
      return;
    }
    spans.push_back({master, 0, n - 1});
  } else {
    // one master for the whole path where a joint allows it: the largest monotonic travel, ties
    // to the lower joint (the paper's base)
    int best = -1;
    double travel = 0;
    for (int j = 0; j < 6; ++j) {
      const double d = std::abs(ref.path_q.back()[j] - ref.path_q.front()[j]);
      if (first_reversal(T, j) == n && d > travel + 1e-6) best = j, travel = d;
    }
    if (best >= 0) {
      spans.push_back({best, 0, n - 1});
    } else {
      // else the fastest joint in path terms leads until it slows below kHandOver of the fastest
      int m = largest(T[0]);
      double dir = T[0][m] >= 0 ? 1 : -1;
      int first = 0;
      for (int k = 1; k < n; ++k) {
        if (dir * T[k][m] >= kHandOver * T[k].cwiseAbs().maxCoeff()) continue;
        spans.push_back({m, first, k});
        m = largest(T[k]);
        dir = T[k][m] >= 0 ? 1 : -1;
        first = k;
      }
      spans.push_back({m, first, n - 1});
      for (const Span& s : spans)
        if ((s.last - s.first) * ref.dt_s < kMinSegmentS) {
          ref.position_domain_error =
              "no joint moves monotonically for " + num(kMinSegmentS * 1e3) + " ms around " +
              at_time(s.first * ref.dt_s) + " near " + format_point(ref.x[s.first]) + " (joint " +
              std::to_string(s.master + 1) + " would lead for only " +
              num((s.last - s.first) * ref.dt_s * 1e3) +
              " ms): position-domain control cannot follow this contour; track it with tdc";
          return;
        }
    }
  }

  // nodes: the samples along which each master progresses, shared at the segment boundaries
  std::vector<Joints> q, tangent, gravity, inverse;
  const bool has_inverse = ref.path_inverse_dynamics.size() == ref.path_q.size();
  auto keep = [&](int k) {
    q.push_back(ref.path_q[k]);
    tangent.push_back(T[k]);
    gravity.push_back(ref.path_gravity[k]);
    if (has_inverse) inverse.push_back(ref.path_inverse_dynamics[k]);
  };
  keep(0);
  for (const Span& s : spans) {
    MasterSegment seg;
    seg.master = s.master;
    seg.direction = T[(s.first + s.last) / 2][s.master] >= 0 ? 1 : -1;
    seg.first = static_cast<int>(q.size()) - 1;
    for (int k = s.first + 1; k <= s.last; ++k) {
      const double progress = seg.direction * (ref.path_q[k][s.master] - q.back()[s.master]);
      if (progress > kNodeProgress) {
        keep(k);
      } else if (k == s.last && int(q.size()) - 1 > seg.first) {
        // the segment ends on its boundary sample, which the next segment starts from
        q.back() = ref.path_q[k], tangent.back() = T[k], gravity.back() = ref.path_gravity[k];
        if (has_inverse) inverse.back() = ref.path_inverse_dynamics[k];
      }
    }
    if (int(q.size()) - 1 == seg.first) {
      ref.position_domain_error = "the master joint " + std::to_string(s.master + 1) +
                                  " does not move between " + at_time(s.first * ref.dt_s) +
                                  " and " + at_time(s.last * ref.dt_s);
      ref.segments.clear();
      return;
    }
    seg.last = static_cast<int>(q.size()) - 1;
    seg.end_sample = s.last;
    ref.segments.push_back(seg);
  }
  ref.path_q = std::move(q);
  ref.path_tangent = std::move(tangent);
  ref.path_gravity = std::move(gravity);
  if (has_inverse) ref.path_inverse_dynamics = std::move(inverse);
}

const char* to_string(StepShape shape) {
  return shape == StepShape::Ramp ? "ramp" : "step";
}

Reference make_step_reference(const RobotModel& robot, const mjModel& plant, const Joints& start,
                              const Joints& target, int master, StepShape shape, double duration_s,
                              double dt_s) {
  const Joints delta = target - start;
  if (master == kAutoMaster) master = largest(delta);
  if (!(std::abs(delta[master]) > 1e-9))
    throw_bad_input("step: the master joint " + std::to_string(master + 1) +
                    " must move for a position-domain step (its start equals its target): "
                    "choose a joint that moves, or --master auto");
  // a ramp runs the step as the robot can: all joints leave together and arrive together, the
  // slowest one at its speed limit. A true step jumps at the first sample
  double move_s = 0;
  if (shape == StepShape::Ramp)
    for (int j = 0; j < 6; ++j) move_s = std::max(move_s, std::abs(delta[j]) / robot.speed_max[j]);
  if (!(duration_s > 0 && duration_s / dt_s + 1 <= double(kMaxSamples)))
    throw_bad_setting("duration_s", "duration_s: " + num(duration_s) + " s at " + num(1 / dt_s) +
                                        " Hz is not a positive run of at most " +
                                        std::to_string(kMaxSamples) + " samples");
  const int arrival = std::max(1, static_cast<int>(std::ceil(move_s / dt_s - 1e-9)));
  const int n = std::max(static_cast<int>(std::llround(duration_s / dt_s)), arrival) + 1;
  Reference ref;
  ref.dt_s = dt_s;
  const MjDataPtr scratch = make_data(plant);
  for (int k = 0; k < n; ++k) {
    const double f = k >= arrival ? 1.0 : shape == StepShape::Step ? 0.0 : k * dt_s / move_s;
    const Joints q = start + f * delta;
    ref.q.push_back(q);
    ref.dq.push_back(shape == StepShape::Ramp && k < arrival ? Joints(delta / move_s)
                                                             : Joints::Zero());
    ref.x.push_back(forward_kinematics(robot, q).p);
    ref.gravity.push_back(gravity_torque(plant, *scratch, q));
  }
  // the master-parameterised form is the same joint-space line, sampled in the master
  const int nodes = 1001;
  for (int i = 0; i < nodes; ++i) {
    const Joints q = start + (double(i) / (nodes - 1)) * delta;
    ref.path_q.push_back(q);
    ref.path_tangent.push_back(delta);
    ref.path_gravity.push_back(gravity_torque(plant, *scratch, q));
  }
  MasterSegment seg;
  seg.master = master;
  seg.direction = delta[master] > 0 ? 1 : -1;
  seg.first = 0;
  seg.last = nodes - 1;
  seg.end_sample = arrival;
  ref.segments.push_back(seg);
  // the step's time samples get their inverse dynamics; its path has no time: its gravity
  fill_inverse_dynamics(plant, ref);
  ref.path_inverse_dynamics = ref.path_gravity;
  return ref;
}

}  // namespace urtrace
