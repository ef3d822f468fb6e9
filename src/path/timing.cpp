#include "urtrace/path/timing.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "urtrace/error.hpp"
#include "urtrace/io/format.hpp"

namespace urtrace {

double QuinticTiming::s(double t) const {
  const double x = std::clamp(t / duration_s, 0.0, 1.0);
  return length_m * x * x * x * (10 + x * (-15 + 6 * x));
}

double QuinticTiming::s_dot(double t) const {
  const double x = std::clamp(t / duration_s, 0.0, 1.0);
  return length_m / duration_s * 30 * x * x * (1 - x) * (1 - x);
}

// ---- the tabulated timing ---------------------------------------------------------------------

std::size_t TabulatedTiming::cell_at(double t) const {
  const auto it = std::upper_bound(t_s_.begin(), t_s_.end(), t);
  const std::size_t i = it == t_s_.begin() ? 0 : std::size_t(it - t_s_.begin()) - 1;
  return std::min(i, t_s_.size() - 2);
}

double TabulatedTiming::s(double t) const {
  if (t <= 0) return 0;
  if (t >= duration_s()) return length_m();
  const std::size_t k = cell_at(t);
  const double tau = t - t_s_[k];
  const double u = (x_[k + 1] - x_[k]) / (2 * (s_m_[k + 1] - s_m_[k]));
  return std::min(s_m_[k] + std::sqrt(x_[k]) * tau + 0.5 * u * tau * tau, s_m_[k + 1]);
}

double TabulatedTiming::s_dot(double t) const {
  if (t <= 0 || t >= duration_s()) return 0;
  const std::size_t k = cell_at(t);
  const double u = (x_[k + 1] - x_[k]) / (2 * (s_m_[k + 1] - s_m_[k]));
  return std::max(0.0, std::sqrt(x_[k]) + u * (t - t_s_[k]));
}

double TabulatedTiming::s_ddot(double t) const {
  if (t < 0 || t > duration_s()) return 0;
  const std::size_t k = cell_at(t);
  return (x_[k + 1] - x_[k]) / (2 * (s_m_[k + 1] - s_m_[k]));
}

TabulatedTiming TabulatedTiming::stretched(double duration_s) const {
  const double c = duration_s / this->duration_s();
  if (!(c >= 1 - 1e-12) || !std::isfinite(c))
    throw_bad_input("a timing of " + format_number(this->duration_s()) +
                    " s cannot be stretched to " + format_number(duration_s) + " s");
  TabulatedTiming out = *this;
  for (double& x : out.x_) x /= c * c;
  for (double& t : out.t_s_) t *= c;
  return out;
}

// ---- TOPP-RA ----------------------------------------------------------------------------------

namespace {

// a constraint α·u + β·x ≤ γ on a cell's path acceleration u = s̈ and its start's x = ṡ², with
// γ ≥ 0 so that rest (u = x = 0) always satisfies it
struct Row {
  double alpha, beta, gamma;
};

// the constraints of cell k: every limit at its start (x) and at its end (x + 2Δu), and the end
// within [0, x_end_max]
void cell_rows(const PathDerivatives& p, const TimingLimits& lim, std::size_t k, double x_end_max,
               std::vector<Row>& rows) {
  rows.clear();
  const double d = p.s_m[k + 1] - p.s_m[k];
  for (int end = 0; end < 2; ++end) {
    const Joints& dq = end ? p.dq_end[k] : p.dq_begin[k];
    const Joints& ddq = end ? p.ddq_end[k] : p.ddq_begin[k];
    // at the end, x_end = x + 2Δu: a row a·u + b·x_end ≤ c becomes (a + 2Δb)·u + b·x ≤ c
    const double w = end ? 2 * d : 0;
    for (int j = 0; j < 6; ++j) {
      if (std::isfinite(lim.speed_rad_s[j])) {
        const double b = dq[j] * dq[j];
        rows.push_back({w * b, b, lim.speed_rad_s[j] * lim.speed_rad_s[j]});
      }
      if (std::isfinite(lim.accel_rad_s2[j])) {
        rows.push_back({dq[j] + w * ddq[j], ddq[j], lim.accel_rad_s2[j]});
        rows.push_back({-dq[j] - w * ddq[j], -ddq[j], lim.accel_rad_s2[j]});
      }
    }
    if (std::isfinite(lim.path_speed_m_s))
      rows.push_back({w, 1, lim.path_speed_m_s * lim.path_speed_m_s});
  }
  rows.push_back({2 * d, 1, x_end_max});  // x_end ≤ the end's controllable top
  rows.push_back({-2 * d, -1, 0});        // x_end ≥ 0
}

// the largest x ≥ 0 for which some u satisfies every row (x_top where nothing bounds it): each
// row with α = 0 bounds x alone, every pair of a lower bound on u (α < 0) and an upper one
// (α > 0) bounds x by their crossing (Fourier–Motzkin on two variables)
double largest_x(const std::vector<Row>& rows, double x_top) {
  double x = x_top;
  for (const Row& r : rows)
    if (r.alpha == 0 && r.beta > 0) x = std::min(x, r.gamma / r.beta);
  for (const Row& lo : rows) {
    if (!(lo.alpha < 0)) continue;
    // u ≥ a_l + b_l·x
    const double al = lo.gamma / lo.alpha, bl = -lo.beta / lo.alpha;
    for (const Row& hi : rows) {
      if (!(hi.alpha > 0)) continue;
      // u ≤ a_h + b_h·x
      const double ah = hi.gamma / hi.alpha, bh = -hi.beta / hi.alpha;
      if (bl - bh > 0) x = std::min(x, (ah - al) / (bl - bh));
    }
  }
  return std::max(0.0, x);
}

// the largest u the rows allow at x (the smallest upper bound; the lower bounds hold at a
// controllable x up to round-off)
double largest_u(const std::vector<Row>& rows, double x) {
  double u = INFINITY;
  for (const Row& r : rows)
    if (r.alpha > 0) u = std::min(u, (r.gamma - r.beta * x) / r.alpha);
  return u;
}

// a relative jump of q' above this between two cells is a corner, at which the path stops
constexpr double kCornerJump = 1e-6;

std::string joint_limit(int j, const char* what) {
  return "joint " + std::to_string(j + 1) + " " + what;
}

}  // namespace

TabulatedTiming time_optimal_timing(const PathDerivatives& p, const TimingLimits& lim) {
  const std::size_t n = p.s_m.size();
  if (n < 2 || p.dq_begin.size() != n - 1 || p.dq_end.size() != n - 1 ||
      p.ddq_begin.size() != n - 1 || p.ddq_end.size() != n - 1 || p.point_m.size() != n)
    throw_bad_input("time_optimal_timing: a grid of N + 1 points needs N cells of derivatives");
  for (std::size_t k = 0; k + 1 < n; ++k)
    if (!(p.s_m[k + 1] > p.s_m[k]))
      throw_bad_input("time_optimal_timing: the grid's arc lengths must increase");

  // backward: the largest x of every grid point from which the path can still end at rest
  // (x at the end = 0); rest itself is always controllable, so no set is empty
  std::vector<double> top(n, 0.0);
  std::vector<Row> rows;
  for (std::size_t k = n - 1; k-- > 0;) {
    cell_rows(p, lim, k, top[k + 1], rows);
    top[k] = largest_x(rows, INFINITY);
    // where q' jumps between two cells (a sharp corner) no speed but rest keeps the acceleration
    // bounded: the path stops there
    if (k > 0 && (p.dq_end[k - 1] - p.dq_begin[k]).norm() >
                     kCornerJump * std::max(p.dq_end[k - 1].norm(), p.dq_begin[k].norm()))
      top[k] = 0;
    if (!std::isfinite(top[k]))
      throw_bad_input(
          "time_optimal_timing: no limit bounds the path speed: give a path speed or "
          "joint speed limit");
  }

  // forward: from rest, the largest path acceleration that stays controllable
  TabulatedTiming out;
  out.s_m_ = p.s_m;
  out.x_.assign(n, 0.0);
  out.t_s_.assign(n, 0.0);
  for (std::size_t k = 0; k + 1 < n; ++k) {
    cell_rows(p, lim, k, top[k + 1], rows);
    const double d = p.s_m[k + 1] - p.s_m[k];
    const double u = largest_u(rows, out.x_[k]);
    out.x_[k + 1] = std::clamp(out.x_[k] + 2 * d * u, 0.0, top[k + 1]);
    const double v = std::sqrt(out.x_[k]) + std::sqrt(out.x_[k + 1]);
    if (!(v > 0))
      throw_infeasible("the path cannot be followed at any speed near " +
                       format_point(p.point_m[k]) + " (arc length " + format_number(p.s_m[k], 4) +
                       " m): a joint would need an unbounded speed there (a singularity)");
    out.t_s_[k + 1] = out.t_s_[k] + 2 * d / v;
  }
  out.x_.back() = 0;
  out.optimal_s_ = out.t_s_.back();

  // the limits that bind: within 1 % of a limit at a cell's start
  struct Span {
    double length = 0, best_from = 0, best_to = 0, run_from = -1;
  };
  std::map<std::string, Span> spans;
  auto note = [&](const std::string& name, bool binds, std::size_t k) {
    Span& s = spans[name];
    if (binds) {
      s.length += p.s_m[k + 1] - p.s_m[k];
      if (s.run_from < 0) s.run_from = p.s_m[k];
      if (p.s_m[k + 1] - s.run_from > s.best_to - s.best_from)
        s.best_from = s.run_from, s.best_to = p.s_m[k + 1];
    } else {
      s.run_from = -1;
    }
  };
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const double x = out.x_[k], v = std::sqrt(x);
    const double u = (out.x_[k + 1] - x) / (2 * (p.s_m[k + 1] - p.s_m[k]));
    for (int j = 0; j < 6; ++j) {
      note(joint_limit(j, "speed"), std::abs(p.dq_begin[k][j]) * v >= 0.99 * lim.speed_rad_s[j], k);
      note(joint_limit(j, "acceleration"),
           std::abs(p.dq_begin[k][j] * u + p.ddq_begin[k][j] * x) >= 0.99 * lim.accel_rad_s2[j], k);
    }
    note("path speed", v >= 0.99 * lim.path_speed_m_s, k);
  }
  const double length = p.s_m.back();
  for (const auto& [name, s] : spans) {
    if (!(s.length > 0)) continue;
    BindingLimit b;
    b.limit = name;
    b.from_m = s.best_from;
    b.to_m = s.best_to;
    b.share = s.length / length;
    const auto mid = std::lower_bound(p.s_m.begin(), p.s_m.end(), (s.best_from + s.best_to) / 2);
    b.at_m = p.point_m[std::min<std::size_t>(std::size_t(mid - p.s_m.begin()), n - 1)];
    out.binding_.push_back(b);
  }
  std::sort(out.binding_.begin(), out.binding_.end(),
            [](const BindingLimit& a, const BindingLimit& b) { return a.share > b.share; });
  return out;
}

}  // namespace urtrace
