#include "urtrace/plan/potential_field.hpp"

#include <array>
#include <chrono>
#include <cmath>
#include <numbers>
#include <utility>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "../tune/random.hpp"
#include "urtrace/error.hpp"
#include "urtrace/io/format.hpp"
#include "urtrace/io/json.hpp"

namespace urtrace {
namespace {

using Clock = std::chrono::steady_clock;

// ρ of the paper's obstacle term: distance to the centre (sphere) or axis (capsule), or to the
// surface (box), floored to keep the term finite
double core_distance(const Obstacle& o, const Distance& d) {
  const double rho = o.type == ObstacleType::Box ? d.d : d.d + o.radius_m;
  return std::max(rho, 1e-6);
}

// ∇U of the point field. The paper's terms k/ρ (eqs. 12, 14) never vanish, so its goal is not
// the field's minimum (the GNRON problem); with gnron_n > 0 every repulsive term is multiplied by
// ρ_g^n, which vanishes at the goal (Ge & Cui's fix, reference/methods.md §4)
Vec3 point_gradient(const FieldParameters& f, const Vec3& start, const Vec3& goal,
                    const std::vector<Obstacle>& obstacles, const Vec3& p) {
  Vec3 g = f.k_a * (p - goal);  // paper eq. (13)
  const double rho_g = (p - goal).norm();
  const double gn = f.gnron_n > 0 ? std::pow(rho_g, f.gnron_n) : 1.0;
  // ∇(ρ_g^n) = n ρ_g^(n-2) (p - goal)
  const Vec3 dgn = f.gnron_n > 0 && rho_g > 1e-12
                       ? Vec3(f.gnron_n * std::pow(rho_g, f.gnron_n - 2) * (p - goal))
                       : Vec3::Zero();
  const Vec3 rs = p - start;
  const double rho_s = rs.norm();
  if (rho_s > 1e-9)  // paper eq. (12): k_r/ρ_s
    g += f.k_r * (dgn / rho_s - gn * rs / (rho_s * rho_s * rho_s));
  for (const Obstacle& o : obstacles) {
    const Distance d = distance_to(o, p);
    if (f.kind == FieldKind::Paper) {
      const double rho = core_distance(o, d);  // paper eq. (14): k_o/ρ
      g += f.k_o * (dgn / rho - gn * d.direction / (rho * rho));
    } else if (d.d < f.influence_m) {
      const double dd = std::max(d.d, 1e-6);
      const double a = 1 / dd - 1 / f.influence_m;
      g += f.k_o * (0.5 * a * a * dgn - a / (dd * dd) * gn * d.direction);
    }
  }
  return g;
}

double turning(const std::vector<Vec3>& pts) {
  double sum = 0;
  for (std::size_t i = 1; i + 1 < pts.size(); ++i) {
    const Vec3 a = pts[i] - pts[i - 1], b = pts[i + 1] - pts[i];
    if (a.norm() < 1e-12 || b.norm() < 1e-12) continue;
    sum += std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0));
  }
  return sum;
}

double length(const std::vector<Vec3>& pts) {
  double sum = 0;
  for (std::size_t i = 1; i < pts.size(); ++i) sum += (pts[i] - pts[i - 1]).norm();
  return sum;
}

// true when start, goal and every obstacle lie in one horizontal plane: walks stay in it
bool planar_scene(const Vec3& start, const Vec3& goal, const std::vector<Obstacle>& obstacles) {
  auto same = [&](double z) { return std::abs(z - start.z()) < 1e-12; };
  if (!same(goal.z())) return false;
  for (const Obstacle& o : obstacles)
    if (o.type != ObstacleType::Sphere || !same(o.center_m.z())) return false;
  return true;
}

// progress towards the goal measured over windows of steps: a window that ends having gained less
// than a tenth of what its steps could give is a stall (a local minimum, or a saddle)
struct StallMonitor {
  int window;
  double min_gain;
  double best, window_start;
  int steps = 0;
  StallMonitor(const DescentSettings& s, double distance)
      : window(s.stall_window),
        min_gain(0.1 * s.step_m * s.stall_window),
        best(distance),
        window_start(distance) {}
  bool stalled(double distance) {
    best = std::min(best, distance);
    if (++steps < window) return false;
    const bool stall = window_start - best < min_gain;
    steps = 0;
    window_start = best;
    return stall;
  }
  void restart(double distance) { best = window_start = distance, steps = 0; }
};

// at a stall: true (and the result a local minimum) once every escape is used, else counts one
bool out_of_escapes(PlanResult& r, const DescentSettings& s) {
  if (r.escapes_used < s.escapes) {
    ++r.escapes_used;
    return false;
  }
  r.status = PlanStatus::LocalMinimum;
  r.detail = "no progress towards the goal after " + std::to_string(r.escapes_used) +
             " random-walk escapes";
  return true;
}

// an escape: `steps` random steps, each redrawn (up to 20 times) until it keeps clear
template <typename State, typename Draw, typename Clear>
void random_walk(State& x, int steps, Draw draw, Clear clear, std::vector<State>& path) {
  for (int k = 0; k < steps; ++k)
    for (int attempt = 0; attempt < 20; ++attempt) {
      const State next = draw(x);
      if (clear(next)) {
        x = next;
        path.push_back(x);
        break;
      }
    }
}

// one station's equilibrium of the contour field
struct Station {
  Vec3 x = Vec3::Zero();
  double residual_m = INFINITY;  // |F|/k_a at x
  int iterations = 0;
  std::string why;  // when not converged
};

// a root of a scalar g(s) along a line that is free of obstacles near s0, where g → −∞ as the
// line nears an obstacle behind it (s decreasing) and → +∞ ahead of one or far away (g ≈ k s):
// bracketed by steps of growing length from s0, each shorter than half the clearance (so the
// bracket holds no obstacle), then Newton's method with a central-difference slope, safeguarded
// by bisection. `eval(s, clearance)` returns g(s) and sets the clearance there
struct Root {
  double s = 0, g = INFINITY;
  int iterations = 0;
  std::string why;
};
template <typename Eval>
Root bracketed_root(Eval eval, double s0, double k, double tolerance, int max_iterations) {
  Root r;
  double cl;
  r.s = s0, r.g = eval(s0, cl);
  auto done = [&](double s, double g) {
    if (std::abs(g) < std::abs(r.g) || s == s0) r.s = s, r.g = g;
    return std::abs(g) <= tolerance;
  };
  if (done(s0, r.g)) return r;
  const double dir = r.g > 0 ? -1 : 1;
  double step = std::abs(r.g) / k, lo = s0, g_lo = r.g, hi = s0, g_hi = r.g;
  for (;; step *= 2) {
    if (++r.iterations > max_iterations) {
      r.why = "no sign change of the residual found";
      return r;
    }
    const double next = hi + dir * (std::isfinite(cl) ? std::min(step, 0.5 * cl) : step);
    const double g_next = eval(next, cl);
    if (done(next, g_next)) return r;
    if ((g_next > 0) != (g_hi > 0)) {
      lo = hi, g_lo = g_hi, hi = next, g_hi = g_next;
      break;
    }
    hi = next, g_hi = g_next;
  }
  // orient the bracket so that g(lo) < 0 < g(hi), and start from its better end
  if (g_lo > 0) std::swap(lo, hi), std::swap(g_lo, g_hi);
  double s = std::abs(g_lo) < std::abs(g_hi) ? lo : hi;
  while (r.iterations++ < max_iterations) {
    const double g = eval(s, cl);
    if (done(s, g)) return r;
    (g < 0 ? lo : hi) = s;
    // the slope's step: small against the clearance (the length over which the repulsion
    // changes), and inside the bracket
    const double ds = 1e-5 * std::min({std::isfinite(cl) ? cl : 1.0, std::abs(hi - lo), 1.0});
    const double slope = (eval(s + ds, cl) - eval(s - ds, cl)) / (2 * ds);
    double next = s - g / slope;
    // Newton's step unless it leaves the bracket (or the slope is useless): bisection
    if (!std::isfinite(next) || (next - lo) * (next - hi) >= 0) next = 0.5 * (lo + hi);
    if (next == s) {
      r.why = "the bracket shrank to rounding";
      return r;
    }
    s = next;
  }
  r.why = "iteration limit";
  return r;
}

// F(x) = k_a (x − c) + P ∇U(x) = 0 at a station c, U = Σ ½k_o(1/d − 1/d0)² (FIRAS) and P the
// projector onto the directions the repulsion may act in. x − c is kept in range(P), so F is too
// and the unknown is y in x = c + B y, B an orthonormal basis of range(P): G(y) = Bᵀ F.
// The equilibria lie where the repulsion's stiffness (k_o/d⁴, ~6·10⁷ N/m for the paper's sphere)
// dwarfs k_a, a few µm inside the range d0, across which that stiffness jumps from 0: a plain
// Newton iteration bounces across the range's edge, so every step is followed by an exact solve
// along the stiff direction (a bracketed scalar root, which the jump cannot defeat)
struct EquilibriumSolver {
  const FieldParameters& f;
  const std::vector<Obstacle>& obstacles;
  double tolerance_m;
  int max_iterations;

  // ∇U at p and the smallest signed distance to an obstacle (≤ 0: inside, ∇U undefined), with
  // the direction out of the nearest obstacle
  Vec3 repulsion_gradient(const Vec3& p, double& clearance, Vec3& away) const {
    Vec3 g = Vec3::Zero();
    clearance = INFINITY;
    away = Vec3::UnitZ();
    for (const Obstacle& o : obstacles) {
      const Distance d = distance_to(o, p);
      if (d.d < clearance) clearance = d.d, away = d.direction;
      if (d.d > 0 && d.d < f.influence_m)
        g -= f.k_o * (1 / d.d - 1 / f.influence_m) / (d.d * d.d) * d.direction;
    }
    return g;
  }

  // lift: x = c + h e_z, G(h) = k_a h + ∂U/∂z, a scalar root from the previous station's h. On a
  // vertical line every free interval holds one: G → −∞ just above an obstacle, +∞ just below
  // one, and G = k_a h far up or down
  Station lift(const Vec3& c, double h) const {
    Station st;
    double clearance;
    Vec3 away;
    auto G = [&](double z, double& cl) {
      return f.k_a * z + repulsion_gradient(c + z * Vec3::UnitZ(), cl, away).z();
    };
    (void)G(h, clearance);
    // the station moved under an obstacle: up and out of it (a lift goes over)
    for (int k = 0; clearance <= 0 && k < 10000; ++k) G(h += std::max(-clearance, 1e-4), clearance);
    st.x = c + h * Vec3::UnitZ();
    if (clearance <= 0) {
      st.why = "could not leave the obstacle";
      return st;
    }
    const Root r = bracketed_root(G, h, f.k_a, tolerance_m * f.k_a, max_iterations);
    st.x = c + r.s * Vec3::UnitZ();
    st.residual_m = std::abs(r.g) / f.k_a;
    st.iterations = r.iterations;
    st.why = r.why;
    return st;
  }

  // across: x = c + B y with B = [u v] spanning the plane normal to the tangent. Damped Newton on
  // G(y) = k_a y + Bᵀ ∇U(c + B y) with a central-difference Jacobian and backtracking on |G|;
  // each trial point is first corrected along the in-plane direction out of the nearest obstacle
  // to the root of G's component there. Steps are shorter than half the clearance, so the segment
  // to a trial point is free
  Station across(const Vec3& c, const Vec3& tangent, const Vec3& displacement) const {
    Station st;
    const Vec3 t = tangent.normalized();
    const Vec3 u = t.unitOrthogonal(), v = t.cross(u);
    Eigen::Matrix<double, 3, 2> B;
    B << u, v;
    double clearance;
    Vec3 away;
    auto G = [&](const Eigen::Vector2d& y, double& cl) {
      return Eigen::Vector2d(f.k_a * y + B.transpose() * repulsion_gradient(c + B * y, cl, away));
    };
    Eigen::Vector2d y = B.transpose() * displacement;  // continuation, projected on the plane
    Eigen::Vector2d g = G(y, clearance);
    // the in-plane direction out of the nearest obstacle (zero if that is along the tangent)
    auto out_of_nearest = [&]() {
      const Eigen::Vector2d n = B.transpose() * away;
      return n.norm() > 1e-9 ? Eigen::Vector2d(n.normalized()) : Eigen::Vector2d::Zero();
    };
    // the station moved into an obstacle: out of it within the plane
    for (int k = 0; clearance <= 0 && k < 10000; ++k) {
      Eigen::Vector2d n = out_of_nearest();
      if (n.isZero()) n = Eigen::Vector2d::UnitX();
      g = G(y += std::max(-clearance, 1e-4) * n, clearance);
    }
    st.x = c + B * y;
    if (clearance <= 0) {
      st.why = "could not leave the obstacle";
      return st;
    }
    // the stiff direction's correction of a free point: false if it fails
    auto correct = [&](Eigen::Vector2d& w, Eigen::Vector2d& gw, double& cl) {
      if (!(cl < f.influence_m)) return true;  // out of every range: nothing stiff
      const Eigen::Vector2d n = out_of_nearest();
      if (n.isZero()) return true;
      const Eigen::Vector2d w0 = w;
      const Root r =
          bracketed_root([&](double s, double& c_s) { return n.dot(G(w0 + s * n, c_s)); }, 0.0,
                         f.k_a, 0.1 * tolerance_m * f.k_a, max_iterations);
      st.iterations += r.iterations;
      if (!r.why.empty()) return false;
      w = w0 + r.s * n, gw = G(w, cl);
      return true;
    };
    if (!correct(y, g, clearance)) {
      st.why = "the stiff direction's root was not found";
      return st;
    }
    while (!(g.norm() <= tolerance_m * f.k_a)) {
      if (st.iterations++ >= max_iterations) {
        st.why = "iteration limit";
        break;
      }
      Eigen::Matrix2d J;
      const double h = 1e-5 * std::min(clearance, f.influence_m);
      double cl;
      for (int i = 0; i < 2; ++i) {
        const Eigen::Vector2d e = h * Eigen::Vector2d::Unit(i);
        J.col(i) = (G(y + e, cl) - G(y - e, cl)) / (2 * h);
      }
      Eigen::Vector2d p = J.fullPivLu().solve(-g);
      if (!p.allFinite()) p = -g / f.k_a;
      double alpha = std::min(1.0, 0.5 * clearance / p.norm());
      bool moved = false;
      for (int halving = 0; halving < 40 && !moved; ++halving, alpha /= 2) {
        Eigen::Vector2d y_t = y + alpha * p, g_t = G(y_t, cl);
        if (cl > 0 && correct(y_t, g_t, cl) && g_t.norm() <= (1 - 1e-4 * alpha) * g.norm())
          y = y_t, g = g_t, clearance = cl, moved = true;
      }
      if (!moved) {
        st.why = "no step reduces |F|";
        break;
      }
    }
    st.x = c + B * y;
    st.residual_m = g.norm() / f.k_a;
    return st;
  }
};
}  // namespace

void FieldParameters::validate() const {
  // beyond these the field's products overflow to infinity and its gradient to NaN
  auto at_least_zero = [](const char* name, double v, double most) {
    if (!(v >= 0 && v <= most))
      throw_bad_setting(name, std::string(name) + " must lie in [0, " + format_number(most) +
                                  "], got " + format_number(v));
  };
  at_least_zero("k_r", k_r, 1e12);
  at_least_zero("k_a", k_a, 1e12);
  at_least_zero("k_o", k_o, 1e12);
  at_least_zero("gnron_n", gnron_n, 8);
  if (!(influence_m > 0 && std::isfinite(influence_m)))
    throw_bad_setting("influence_m",
                      "influence_m must be positive and finite, got " + format_number(influence_m));
}

void DescentSettings::validate() const {
  auto positive = [](const char* name, double v) {
    if (!(v > 0 && std::isfinite(v)))
      throw_bad_setting(
          name, std::string(name) + " must be positive and finite, got " + format_number(v));
  };
  positive("step_m", step_m);
  positive("tolerance_m", tolerance_m);
  positive("equilibrium_tolerance_m", equilibrium_tolerance_m);
  if (!(margin_m >= 0 && std::isfinite(margin_m)))
    throw_bad_setting("margin_m",
                      "margin_m must be finite and not negative, got " + format_number(margin_m));
  auto at_least = [](const char* name, int v, int lo) {
    if (v < lo)
      throw_bad_setting(name, std::string(name) + " must be at least " + std::to_string(lo) +
                                  ", got " + std::to_string(v));
  };
  at_least("max_iterations", max_iterations, 1);
  at_least("stall_window", stall_window, 1);
  at_least("escapes", escapes, 0);
  at_least("escape_steps", escape_steps, 1);
  at_least("equilibrium_max_iterations", equilibrium_max_iterations, 1);
}

void JointDescentSettings::validate() const {
  if (!(step_rad > 0 && std::isfinite(step_rad)))
    throw_bad_setting("step_rad",
                      "step_rad must be positive and finite, got " + format_number(step_rad));
  if (!(tolerance_rad > 0 && std::isfinite(tolerance_rad)))
    throw_bad_setting("tolerance_rad", "tolerance_rad must be positive and finite, got " +
                                           format_number(tolerance_rad));
  DescentSettings d;  // the rest are the point descent's
  d.max_iterations = max_iterations, d.margin_m = margin_m, d.stall_window = stall_window;
  d.escapes = escapes, d.escape_steps = escape_steps;
  d.validate();
}

const char* to_string(PlanStatus s) {
  switch (s) {
    case PlanStatus::Reached:
      return "reached";
    case PlanStatus::LocalMinimum:
      return "local_minimum";
    case PlanStatus::Collision:
      return "collision";
    case PlanStatus::MaxIterations:
      return "max_iterations";
    case PlanStatus::NotConverged:
      return "not_converged";
  }
  return "unknown";
}

const char* to_string(FieldKind k) {
  return k == FieldKind::Paper ? "paper" : "khatib";
}

double point_clearance(const std::vector<Obstacle>& obstacles, const Vec3& p) {
  double c = INFINITY;
  for (const Obstacle& o : obstacles) c = std::min(c, distance_to(o, p).d);
  return c;
}

double point_potential(const FieldParameters& f, const Vec3& start, const Vec3& goal,
                       const std::vector<Obstacle>& obstacles, const Vec3& p) {
  const double rho_g = (p - goal).norm();
  const double gn = f.gnron_n > 0 ? std::pow(rho_g, f.gnron_n) : 1.0;
  double u = 0.5 * f.k_a * rho_g * rho_g;
  u += f.k_r * gn / std::max((p - start).norm(), 1e-6);
  for (const Obstacle& o : obstacles) {
    const Distance d = distance_to(o, p);
    if (f.kind == FieldKind::Paper) {
      u += f.k_o * gn / core_distance(o, d);
    } else if (d.d < f.influence_m) {
      const double a = 1 / std::max(d.d, 1e-6) - 1 / f.influence_m;
      u += 0.5 * f.k_o * a * a * gn;
    }
  }
  return u;
}

PlanResult plan_point(const FieldParameters& field, const DescentSettings& s, const Vec3& start,
                      const Vec3& goal, const std::vector<Obstacle>& obstacles) {
  field.validate();
  s.validate();
  const auto t0 = Clock::now();
  PlanResult r;
  tune::Engine rng(s.seed);  // portable draws: one seed, one path with any standard library
  const bool planar = planar_scene(start, goal, obstacles);
  Vec3 p = start;
  r.points.push_back(p);
  StallMonitor monitor(s, (p - goal).norm());
  r.status = PlanStatus::MaxIterations;
  for (r.iterations = 0; r.iterations < s.max_iterations; ++r.iterations) {
    const double to_goal = (p - goal).norm();
    if (to_goal < s.tolerance_m) {
      r.status = PlanStatus::Reached;
      break;
    }
    Vec3 g = point_gradient(field, start, goal, obstacles, p);
    if (planar) g.z() = 0;
    const double gn = g.norm();
    if (gn > 1e-300) p -= g / gn * std::min(s.step_m, to_goal);
    r.points.push_back(p);
    if (point_clearance(obstacles, p) < 0) {
      r.status = PlanStatus::Collision;
      r.detail = "the path entered an obstacle";
      break;
    }
    if (!monitor.stalled((p - goal).norm())) continue;
    if (out_of_escapes(r, s)) break;
    // escape: a seeded random walk that keeps out of the obstacles
    random_walk(
        p, s.escape_steps,
        [&](const Vec3& x) {
          const double dx = tune::normal(rng, 0, 1), dy = tune::normal(rng, 0, 1);
          const Vec3 dir(dx, dy, planar ? 0.0 : tune::normal(rng, 0, 1));
          return Vec3(x + 2 * s.step_m * dir.normalized());
        },
        [&](const Vec3& x) { return point_clearance(obstacles, x) > 0; }, r.points);
    monitor.restart((p - goal).norm());
  }
  for (const Vec3& q : r.points) r.clearance_m.push_back(point_clearance(obstacles, q));
  r.min_clearance_m = *std::min_element(r.clearance_m.begin(), r.clearance_m.end());
  r.length_m = length(r.points);
  r.turning_rad = turning(r.points);
  r.final_error_m = (r.points.back() - goal).norm();
  r.planning_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return r;
}

namespace {

// the arm's clearance at q and the obstacle that sets it (-1 without obstacles)
std::pair<double, int> nearest_obstacle(const RobotModel& robot, const Joints& q,
                                        const std::vector<Obstacle>& obstacles) {
  const auto f = link_frames(robot, q);
  double c = INFINITY;
  int nearest = -1;
  for (int b = 0; b < 6; ++b) {
    Vec3 a, e;
    capsule_segment(robot, f, q, b, a, e);
    for (std::size_t k = 0; k < obstacles.size(); ++k) {
      const double d = distance_to_segment(obstacles[k], a, e).d - robot.capsules[b].radius_m;
      if (d < c) c = d, nearest = int(k);
    }
  }
  return {c, nearest};
}

}  // namespace

double arm_clearance(const RobotModel& robot, const Joints& q,
                     const std::vector<Obstacle>& obstacles) {
  return nearest_obstacle(robot, q, obstacles).first;
}

ToolPathClearance tool_path_arm_clearance(const RobotModel& robot, const Mat3& R,
                                          const std::vector<Vec3>& points, const Joints& seed,
                                          const std::vector<Obstacle>& obstacles) {
  ToolPathClearance out;
  IkOptions o;
  o.seed = seed;
  o.equivalents_inside_limits = false;  // continuity, as the contour reference
  for (std::size_t i = 0; i < points.size(); ++i) {
    const IkResult ik = inverse_kinematics(robot, {points[i], R}, o);
    if (ik.status == IkStatus::Unreachable) {
      out.unreachable = int(i);
      break;
    }
    o.seed = ik.solutions[0].q;
    const auto [c, k] = nearest_obstacle(robot, *o.seed, obstacles);
    if (c < out.min_clearance_m) out.min_clearance_m = c, out.at = int(i), out.obstacle = k;
  }
  return out;
}

PlanResult plan_whole_arm(const RobotModel& robot, const FieldParameters& field,
                          const JointDescentSettings& joint, const Joints& q_start,
                          const Joints& q_goal, const std::vector<Obstacle>& obstacles) {
  field.validate();
  joint.validate();
  // the descent's machinery (stall monitor, escapes) is the point planner's, in joint space
  DescentSettings s;
  s.step_m = joint.step_rad;
  s.tolerance_m = joint.tolerance_rad;
  s.max_iterations = joint.max_iterations;
  s.margin_m = joint.margin_m;
  s.stall_window = joint.stall_window;
  s.escapes = joint.escapes;
  s.escape_steps = joint.escape_steps;
  s.seed = joint.seed;
  const auto t0 = Clock::now();
  PlanResult r;
  tune::Engine rng(s.seed);  // portable draws: one seed, one path with any standard library
  Joints q = q_start;
  r.q.push_back(q);
  StallMonitor monitor(s, (q - q_goal).norm());
  r.status = PlanStatus::MaxIterations;
  for (r.iterations = 0; r.iterations < s.max_iterations; ++r.iterations) {
    const double to_goal = (q - q_goal).norm();
    if (to_goal < s.tolerance_m) {
      r.status = PlanStatus::Reached;
      break;
    }
    // attraction in joint space; repulsion on the closest point of every capsule, scaled by
    // ρ_g^n with ρ_g = |q − q_goal| so that the goal configuration is the minimum (GNRON)
    Joints g = field.k_a * (q - q_goal);
    const double gnron = field.gnron_n > 0 ? std::pow(to_goal, field.gnron_n) : 1.0;
    const auto f = link_frames(robot, q);
    for (int b = 0; b < 6; ++b) {
      Vec3 a, e;
      capsule_segment(robot, f, q, b, a, e);
      for (const Obstacle& o : obstacles) {
        const SegmentDistance sd = distance_to_segment(o, a, e);
        const double d = std::max(sd.d - robot.capsules[b].radius_m, 1e-6);
        if (d >= field.influence_m) continue;
        const Vec3 force =
            gnron * field.k_o * (1 / d - 1 / field.influence_m) / (d * d) * sd.direction;
        // τ = J_pᵀ F for the point, moved by joints 1..b+1
        for (int j = 0; j <= b; ++j) g[j] -= f[j].R.col(2).cross(sd.point - f[j].p).dot(force);
      }
    }
    const double gn = g.norm();
    if (gn > 1e-300) q -= g / gn * std::min(s.step_m, to_goal);
    q = q.cwiseMax(robot.q_min).cwiseMin(robot.q_max);
    r.q.push_back(q);
    if (arm_clearance(robot, q, obstacles) < 0) {
      r.status = PlanStatus::Collision;
      r.detail = "the arm touched an obstacle";
      break;
    }
    if (!monitor.stalled((q - q_goal).norm())) continue;
    if (out_of_escapes(r, s)) break;
    random_walk(
        q, s.escape_steps,
        [&](const Joints& x) {
          Joints dir;
          for (int j = 0; j < 6; ++j) dir[j] = tune::normal(rng, 0, 1);
          return Joints(
              (x + 2 * s.step_m * dir.normalized()).cwiseMax(robot.q_min).cwiseMin(robot.q_max));
        },
        [&](const Joints& x) { return arm_clearance(robot, x, obstacles) > 0; }, r.q);
    monitor.restart((q - q_goal).norm());
  }
  // clearance checked from the geometry alone, at every sample and halfway between samples
  for (std::size_t i = 0; i < r.q.size(); ++i) {
    r.points.push_back(forward_kinematics(robot, r.q[i]).p);
    double c = arm_clearance(robot, r.q[i], obstacles);
    if (i + 1 < r.q.size())
      c = std::min(c, arm_clearance(robot, Joints((r.q[i] + r.q[i + 1]) / 2), obstacles));
    r.clearance_m.push_back(c);
  }
  r.min_clearance_m = *std::min_element(r.clearance_m.begin(), r.clearance_m.end());
  r.length_m = length(r.points);
  r.turning_rad = turning(r.points);
  r.final_error_m =
      (forward_kinematics(robot, r.q.back()).p - forward_kinematics(robot, q_goal).p).norm();
  r.planning_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return r;
}

ContourFollowResult follow_contour(const FieldParameters& field, const DescentSettings& s,
                                   const Contour& contour, const std::vector<Obstacle>& obstacles,
                                   int samples) {
  // the attraction is what every station's solve divides by
  if (!(field.k_a > 0) || !std::isfinite(field.k_a))
    throw_bad_setting(
        "k_a", "contour field: k_a must be positive and finite, got " + format_double(field.k_a));
  field.validate();
  s.validate();
  if (samples < 1 || samples > 1'000'000)
    throw_bad_setting("contour_samples",
                      "contour_samples must lie in [1, 1000000], got " + std::to_string(samples));
  const auto t0 = Clock::now();
  ContourFollowResult out;
  out.equilibrium_tolerance_m = s.equilibrium_tolerance_m;
  PlanResult& r = out.plan;
  FieldParameters f = field;
  f.kind = FieldKind::Khatib;
  f.gnron_n = 0;  // the attraction point moves: no fixed goal
  const EquilibriumSolver solver{f, obstacles, s.equilibrium_tolerance_m,
                                 s.equilibrium_max_iterations};
  r.status = PlanStatus::Reached;
  Vec3 displacement = Vec3::Zero();  // continuation: the previous station's x − c
  for (int k = 0; k <= samples; ++k) {
    const double arc = contour.length_m() * k / samples;
    const Vec3 c = contour.point_at(arc);
    // the repulsion acts across the contour only: its component along the tangent would make the
    // tool lag or lead its station and the master joint stall or reverse
    const Station st = s.lift_only ? solver.lift(c, displacement.z())
                                   : solver.across(c, contour.tangent_at(arc), displacement);
    r.iterations += st.iterations;
    out.equilibrium_iterations_max = std::max(out.equilibrium_iterations_max, st.iterations);
    out.equilibrium_residual_max_m = std::max(out.equilibrium_residual_max_m, st.residual_m);
    if (!(st.residual_m <= s.equilibrium_tolerance_m) && r.status == PlanStatus::Reached) {
      r.status = PlanStatus::NotConverged;
      r.detail = "station " + std::to_string(k) + " of " + std::to_string(samples) +
                 ", contour point " + format_point(c) + ": the equilibrium's residual |F|/k_a " +
                 format_double(st.residual_m) + " m after " + std::to_string(st.iterations) +
                 " iterations exceeds the tolerance " + format_double(s.equilibrium_tolerance_m) +
                 " m" + (st.why.empty() ? "" : " (" + st.why + ")");
    }
    r.points.push_back(st.x);
    displacement = st.x - c;
    if (point_clearance(obstacles, st.x) < 0 && r.status == PlanStatus::Reached) {
      r.status = PlanStatus::Collision;
      r.detail = "station " + std::to_string(k) + " lies inside an obstacle";
    }
  }
  double sum = 0;
  for (const Vec3& p : r.points) {
    const double dev = contour.distance(p);
    out.deviation_max_m = std::max(out.deviation_max_m, dev);
    sum += dev;
    r.clearance_m.push_back(point_clearance(obstacles, p));
  }
  out.deviation_mean_m = sum / double(r.points.size());
  r.min_clearance_m = *std::min_element(r.clearance_m.begin(), r.clearance_m.end());
  r.length_m = length(r.points);
  r.turning_rad = turning(r.points);
  r.final_error_m = (r.points.back() - contour.point_at(contour.length_m())).norm();
  r.planning_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return out;
}

void to_json(nlohmann::json& j, const FieldParameters& f) {
  j = {{"kind", to_string(f.kind)},    {"k_r", f.k_r},        {"k_a", f.k_a}, {"k_o", f.k_o},
       {"influence_m", f.influence_m}, {"gnron_n", f.gnron_n}};
}

void to_json(nlohmann::json& j, const DescentSettings& d) {
  j = {{"step_m", d.step_m},
       {"tolerance_m", d.tolerance_m},
       {"max_iterations", d.max_iterations},
       {"margin_m", d.margin_m},
       {"stall_window", d.stall_window},
       {"escapes", d.escapes},
       {"escape_steps", d.escape_steps},
       {"lift_only", d.lift_only},
       {"equilibrium_tolerance_m", d.equilibrium_tolerance_m},
       {"equilibrium_max_iterations", d.equilibrium_max_iterations},
       {"seed", d.seed}};
}

}  // namespace urtrace
