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

// within cell k from t_s_[k] for dt_[k], then at rest at its end until the next cell starts (a
// dwell at a stop)
double TabulatedTiming::raw_s(double t) const {
  if (t <= 0) return 0;
  if (t >= t_s_.back()) return length_m();
  const std::size_t k = cell_at(t);
  const double tau = std::min(t - t_s_[k], dt_[k]);
  const double u = (x_[k + 1] - x_[k]) / (2 * (s_m_[k + 1] - s_m_[k]));
  return std::min(s_m_[k] + std::sqrt(x_[k]) * tau + 0.5 * u * tau * tau, s_m_[k + 1]);
}

double TabulatedTiming::raw_s_dot(double t) const {
  if (t <= 0 || t >= t_s_.back()) return 0;
  const std::size_t k = cell_at(t);
  if (t - t_s_[k] > dt_[k]) return 0;
  const double u = (x_[k + 1] - x_[k]) / (2 * (s_m_[k + 1] - s_m_[k]));
  return std::max(0.0, std::sqrt(x_[k]) + u * (t - t_s_[k]));
}

double TabulatedTiming::raw_s_ddot(double t) const {
  if (t < 0 || t > t_s_.back()) return 0;
  const std::size_t k = cell_at(t);
  if (t - t_s_[k] > dt_[k]) return 0;
  return (x_[k + 1] - x_[k]) / (2 * (s_m_[k + 1] - s_m_[k]));
}

double TabulatedTiming::raw_integral(double t) const {
  if (t <= 0) return 0;
  if (t >= t_s_.back()) return integral_.back() + length_m() * (t - t_s_.back());
  const std::size_t k = cell_at(t);
  const double tau = std::min(t - t_s_[k], dt_[k]), rest = t - t_s_[k] - tau;
  const double u = (x_[k + 1] - x_[k]) / (2 * (s_m_[k + 1] - s_m_[k]));
  return integral_[k] + s_m_[k] * tau + std::sqrt(x_[k]) * tau * tau / 2 + u * tau * tau * tau / 6 +
         s_m_[k + 1] * rest;
}

double TabulatedTiming::s(double t) const {
  if (t <= 0) return 0;
  if (t >= duration_s()) return length_m();
  if (window_s_ == 0) return raw_s(t);
  return std::clamp((raw_integral(t) - raw_integral(t - window_s_)) / window_s_, 0.0, length_m());
}

double TabulatedTiming::s_dot(double t) const {
  if (t <= 0 || t >= duration_s()) return 0;
  if (window_s_ == 0) return raw_s_dot(t);
  return std::max(0.0, (raw_s(t) - raw_s(t - window_s_)) / window_s_);
}

double TabulatedTiming::s_ddot(double t) const {
  if (t < 0 || t > duration_s()) return 0;
  if (window_s_ == 0) return raw_s_ddot(t);
  return (raw_s_dot(t) - raw_s_dot(t - window_s_)) / window_s_;
}

double TabulatedTiming::s_dddot(double t) const {
  if (window_s_ == 0 || t < 0 || t > duration_s()) return 0;
  return (raw_s_ddot(t) - raw_s_ddot(t - window_s_)) / window_s_;
}

TabulatedTiming TabulatedTiming::stretched(double duration_s) const {
  const double c = duration_s / this->duration_s();
  if (!(c >= 1 - 1e-12) || !std::isfinite(c))
    throw_bad_input("a timing of " + format_number(this->duration_s()) +
                    " s cannot be stretched to " + format_number(duration_s) + " s");
  TabulatedTiming out = *this;
  for (double& x : out.x_) x /= c * c;
  for (double& t : out.t_s_) t *= c;
  for (double& t : out.dt_) t *= c;
  for (double& i : out.integral_) i *= c;
  out.window_s_ *= c;
  out.stretch_ *= c;
  return out;
}

// ---- TOPP-RA ----------------------------------------------------------------------------------

namespace {

// a constraint α·u + β·x ≤ γ on a cell's path acceleration u = s̈ and its start's x = ṡ², with
// γ ≥ 0 so that rest (u = x = 0) always satisfies it
struct Row {
  double alpha, beta, gamma;
};

// the constraints of cell k, its joint limits scaled by `scale`: every limit at its start (x)
// and at its end (x + 2Δu), and the end within [0, x_end_max]
void cell_rows(const PathDerivatives& p, const TimingLimits& lim, double scale, std::size_t k,
               double x_end_max, std::vector<Row>& rows) {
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
        rows.push_back({w * b, b, std::pow(scale * lim.speed_rad_s[j], 2)});
      }
      if (std::isfinite(lim.accel_rad_s2[j])) {
        rows.push_back({dq[j] + w * ddq[j], ddq[j], scale * lim.accel_rad_s2[j]});
        rows.push_back({-dq[j] - w * ddq[j], -ddq[j], scale * lim.accel_rad_s2[j]});
      }
    }
    if (const double v = lim.path_speed_at(k); std::isfinite(v))
      rows.push_back({w, 1, std::pow(scale * v, 2)});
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

// q', q'' and q''' at arc length s: linear between the ends of its cell, q''' the slope of q''
// over the cell
struct PathPoint {
  Joints dq, ddq, dddq;
  std::size_t cell;
};

PathPoint path_at(const PathDerivatives& p, double s) {
  const auto it = std::upper_bound(p.s_m.begin(), p.s_m.end(), s);
  std::size_t k = it == p.s_m.begin() ? 0 : std::size_t(it - p.s_m.begin()) - 1;
  k = std::min(k, p.s_m.size() - 2);
  const double d = p.s_m[k + 1] - p.s_m[k], f = std::clamp((s - p.s_m[k]) / d, 0.0, 1.0);
  return {(1 - f) * p.dq_begin[k] + f * p.dq_end[k], (1 - f) * p.ddq_begin[k] + f * p.ddq_end[k],
          (p.ddq_end[k] - p.ddq_begin[k]) / d, k};
}

enum LimitKind { kSpeed, kAccel, kJerk, kPathSpeed };
const char* const kKindNames[] = {"speed", "acceleration", "jerk", "path speed"};

using Intervals = std::vector<std::pair<double, double>>;

// every limit's ratio (value / limit) along `t` sampled every h or less within `within` (all of
// it where empty): visit(time, s, kind, joint, ratio, share) for each, `share` the part of a jerk
// that q' s⃛ makes of its three terms
template <class Visit>
void sample_limits(const TabulatedTiming& t, const PathDerivatives& p, const TimingLimits& lim,
                   double h, const Intervals& within, Visit visit) {
  const Intervals all{{0.0, t.duration_s()}};
  for (const auto& [from, to] : within.empty() ? all : within) {
    const int samples = std::max(1, static_cast<int>(std::ceil((to - from) / h)));
    for (int i = 0; i < samples; ++i) {
      const double time = from + (i + 0.5) * (to - from) / samples;
      const double s = t.s(time), sd = t.s_dot(time), sdd = t.s_ddot(time), sddd = t.s_dddot(time);
      const PathPoint q = path_at(p, s);
      for (int j = 0; j < 6; ++j) {
        visit(time, s, kSpeed, j, std::abs(q.dq[j] * sd) / lim.speed_rad_s[j], 0.0);
        visit(time, s, kAccel, j,
              std::abs(q.dq[j] * sdd + q.ddq[j] * sd * sd) / lim.accel_rad_s2[j], 0.0);
        const double a = q.dq[j] * sddd, b = 3 * q.ddq[j] * sd * sdd, c = q.dddq[j] * sd * sd * sd;
        const double sum = std::abs(a) + std::abs(b) + std::abs(c);
        visit(time, s, kJerk, j, std::abs(a + b + c) / lim.jerk_rad_s3[j],
              sum > 0 ? std::abs(a) / sum : 0.0);
      }
      visit(time, s, kPathSpeed, 0, sd / lim.path_speed_at(q.cell), 0.0);
    }
  }
}

// the step at which the averaged law's limits are checked and the binding ones found [s]
constexpr double kCheckStep = 2.5e-4;
// a limit counts as kept while the checked ratio stays below this
constexpr double kKept = 1.001;
constexpr int kMaxRounds = 40;
// where a limit breaks, the cells it averages over are slowed to this share of what would just
// keep it: a little below, so that the rounds end in a few instead of creeping up to it
constexpr double kSlowing = 0.97;
// a limit binds where the timing runs within this share of it (the slowing's share, less a bit)
constexpr double kBinds = 0.965;

}  // namespace

// the passes of TOPP-RA with every cell's joint limits scaled by scale[k]: the tabulated law,
// unaveraged, resting for `window` at every stop on the way (so that the law averaged over that
// window comes to rest there too)
TabulatedTiming time_optimal_passes(const PathDerivatives& p, const TimingLimits& lim,
                                    const std::vector<double>& scale,
                                    const std::vector<double>& x_cap, double window) {
  const std::size_t n = p.s_m.size();
  // backward: the largest x of every grid point from which the path can still end at rest
  // (x at the end = 0); rest itself is always controllable, so no set is empty
  std::vector<double> top(n, 0.0);
  std::vector<Row> rows;
  for (std::size_t k = n - 1; k-- > 0;) {
    cell_rows(p, lim, scale[k], k, top[k + 1], rows);
    top[k] = largest_x(rows, INFINITY);
    if (!std::isfinite(top[k]))
      throw_bad_input(
          "time_optimal_timing: no limit bounds the path speed: give a path speed or "
          "joint speed limit");
    // where q' jumps between two cells (a sharp corner) no speed but rest keeps the acceleration
    // bounded: the path stops there
    if (k > 0 && (p.dq_end[k - 1] - p.dq_begin[k]).norm() >
                     kCornerJump * std::max(p.dq_end[k - 1].norm(), p.dq_begin[k].norm()))
      top[k] = 0;
    top[k] = std::min(top[k], x_cap[k]);
  }

  // forward: from rest, the largest path acceleration that stays controllable
  TabulatedTiming out;
  out.s_m_ = p.s_m;
  out.x_.assign(n, 0.0);
  out.t_s_.assign(n, 0.0);
  out.dt_.assign(n - 1, 0.0);
  out.integral_.assign(n, 0.0);
  for (std::size_t k = 0; k + 1 < n; ++k) {
    cell_rows(p, lim, scale[k], k, top[k + 1], rows);
    const double d = p.s_m[k + 1] - p.s_m[k];
    const double u = largest_u(rows, out.x_[k]);
    out.x_[k + 1] = k + 2 == n ? 0.0 : std::clamp(out.x_[k] + 2 * d * u, 0.0, top[k + 1]);
    const double v = std::sqrt(out.x_[k]) + std::sqrt(out.x_[k + 1]);
    if (!(v > 0))
      throw_infeasible("the path cannot be followed at any speed near " +
                       format_point(p.point_m[k]) + " (arc length " + format_number(p.s_m[k], 4) +
                       " m): a joint would need an unbounded speed there (a singularity)");
    const double dt = 2 * d / v, uk = (out.x_[k + 1] - out.x_[k]) / (2 * d);
    const double dwell = k + 2 < n && out.x_[k + 1] == 0 ? window : 0.0;
    out.dt_[k] = dt;
    out.t_s_[k + 1] = out.t_s_[k] + dt + dwell;
    out.integral_[k + 1] = out.integral_[k] + p.s_m[k] * dt + std::sqrt(out.x_[k]) * dt * dt / 2 +
                           uk * dt * dt * dt / 6 + p.s_m[k + 1] * dwell;
  }
  out.unbounded_s_ = out.t_s_.back();
  return out;
}

TabulatedTiming time_optimal_timing(const PathDerivatives& p, const TimingLimits& lim) {
  const std::size_t n = p.s_m.size();
  if (n < 2 || p.dq_begin.size() != n - 1 || p.dq_end.size() != n - 1 ||
      p.ddq_begin.size() != n - 1 || p.ddq_end.size() != n - 1 || p.point_m.size() != n)
    throw_bad_input("time_optimal_timing: a grid of N + 1 points needs N cells of derivatives");
  for (std::size_t k = 0; k + 1 < n; ++k)
    if (!(p.s_m[k + 1] > p.s_m[k]))
      throw_bad_input("time_optimal_timing: the grid's arc lengths must increase");
  if (!lim.cell_path_speed_m_s.empty() && lim.cell_path_speed_m_s.size() != n - 1)
    throw_bad_input("time_optimal_timing: a path speed bound per cell needs one for each of the " +
                    std::to_string(n - 1) + " cells");

  std::vector<double> scale(n - 1, 1.0), x_cap(n, INFINITY);
  TabulatedTiming out = time_optimal_passes(p, lim, scale, x_cap, 0.0);
  const double unbounded = out.unbounded_s_;
  bool jerk = false;
  for (int j = 0; j < 6; ++j) jerk = jerk || std::isfinite(lim.jerk_rad_s3[j]);
  if (jerk) {
    // the window that turns the largest change of a joint's acceleration, from −a to +a, into
    // its jerk bound: w = 2a/j
    double window = 0;
    for (int j = 0; j < 6; ++j)
      if (std::isfinite(lim.jerk_rad_s3[j]) && std::isfinite(lim.accel_rad_s2[j]))
        window = std::max(window, 2 * lim.accel_rad_s2[j] / lim.jerk_rad_s3[j]);
    if (!(window > 0))
      throw_bad_input("time_optimal_timing: a jerk bound needs an acceleration bound");
    // where q'' jumps between cells, the acceleration steps by Δq''·ṡ²: held to half the jerk
    // bound times the period, the other half left to the motion's own jerk
    struct Jump {
      std::size_t k;
      Joints step;  ///< Δq'' [rad/m²]
    };
    std::vector<Jump> jumps;
    for (std::size_t k = 1; k + 1 < n; ++k) {
      const Joints d = p.ddq_begin[k] - p.ddq_end[k - 1];
      if (d.cwiseAbs().maxCoeff() > 1e-6 * (1 + std::max(p.ddq_begin[k].cwiseAbs().maxCoeff(),
                                                         p.ddq_end[k - 1].cwiseAbs().maxCoeff())))
        jumps.push_back({k, d});
    }
    auto jump_ratio = [&](const Jump& jump, double x) {
      double r = 0;
      for (int j = 0; j < 6; ++j)
        r = std::max(r,
                     std::abs(jump.step[j]) * x / (0.5 * lim.jerk_rad_s3[j] * lim.jerk_period_s));
      return r;
    };
    for (const Jump& jump : jumps) x_cap[jump.k] = 1 / jump_ratio(jump, 1.0);
    out = time_optimal_passes(p, lim, scale, x_cap, window);
    out.window_s_ = window;
    // where the next round must look: everywhere first, then only where the law changed
    Intervals check;
    for (;; ++out.rounds_) {
      // slow the cells whose averaged speed or acceleration breaks a limit; lengthen the window
      // where a jerk comes from s⃛, else slow the cells there too
      std::vector<double> wanted = scale;
      double widen = 1;
      bool broken = false;
      sample_limits(out, p, lim, kCheckStep, check,
                    [&](double time, double, int kind, int, double ratio, double share) {
                      if (!(ratio > kKept)) return;
                      broken = true;
                      if (kind == kJerk && share >= 0.5) {
                        widen = std::max(widen, std::min(ratio * 1.01, 2.0));
                        return;
                      }
                      // the tabulated cells this sample averages over
                      const std::size_t a = path_at(p, out.raw_s(time - out.window_s_)).cell;
                      const std::size_t b = path_at(p, out.raw_s(time)).cell;
                      for (std::size_t k = a; k <= b; ++k)
                        wanted[k] = std::min(wanted[k], scale[k] * kSlowing / ratio);
                    });
      // the averaged speed where the curvature jumps
      out.jumps_.clear();
      for (const Jump& jump : jumps) {
        double lo = 0, hi = out.duration_s();
        for (int i = 0; i < 60; ++i) {
          const double mid = (lo + hi) / 2;
          (out.s(mid) < p.s_m[jump.k] ? lo : hi) = mid;
        }
        const double speed = out.s_dot(lo), ratio = jump_ratio(jump, speed * speed);
        out.jumps_.push_back({p.s_m[jump.k], p.point_m[jump.k], speed, ratio >= kBinds});
        if (ratio > kKept) {
          // every grid point the window averages over there, held below the speed that keeps it
          broken = true;
          const double x = speed * speed * kSlowing / ratio;
          const std::size_t a = path_at(p, out.raw_s(lo - out.window_s_)).cell;
          const std::size_t b = path_at(p, out.raw_s(lo)).cell + 1;
          for (std::size_t k = a; k <= b; ++k) x_cap[k] = std::min(x_cap[k], x);
        }
      }
      if (!broken) break;
      if (out.rounds_ == kMaxRounds)
        throw_infeasible("the jerk bound could not be met in " + std::to_string(kMaxRounds) +
                         " rounds of local slowing: raise the jerk bound or blend the corners");
      scale = wanted;
      TabulatedTiming next = time_optimal_passes(p, lim, scale, x_cap, out.window_s_ * widen);
      next.window_s_ = out.window_s_ * widen;
      next.rounds_ = out.rounds_;
      next.jumps_ = out.jumps_;
      // a cell whose law is unchanged averages as before unless its window reaches a changed one
      check.clear();
      if (widen == 1) {
        check.emplace_back(0.0, -1.0);  // none yet: an empty list would mean everywhere
        for (std::size_t k = 0; k + 1 < n; ++k) {
          if (next.x_[k] == out.x_[k] && next.x_[k + 1] == out.x_[k + 1] &&
              next.t_s_[k + 1] - next.t_s_[k] == out.t_s_[k + 1] - out.t_s_[k])
            continue;
          const double from = next.t_s_[k], to = next.t_s_[k + 1] + next.window_s_;
          if (from <= check.back().second)
            check.back().second = std::max(check.back().second, to);
          else
            check.emplace_back(from, to);
        }
        if (check.size() == 1) check.emplace_back(0.0, 0.0);  // nothing changed: one sample
        check.erase(check.begin());
      }
      out = std::move(next);
    }
  }
  out.unbounded_s_ = unbounded;

  // the limits that bind (within 3.5 %), by the length of path they hold on
  struct Span {
    double length = 0, from = 0, to = 0, run_from = -1;
    bool on = false;
  };
  std::map<std::string, Span> spans;
  double last_time = -1, last_s = 0;
  auto close_sample = [&](double s) {
    for (auto& [name, span] : spans) {
      if (span.on) {
        span.length += s - last_s;
        if (span.run_from < 0) span.run_from = last_s;
        if (s - span.run_from > span.to - span.from) span.from = span.run_from, span.to = s;
      } else {
        span.run_from = -1;
      }
      span.on = false;
    }
    last_s = s;
  };
  // a report, not a guarantee: on very long paths it looks every duration/200 000
  sample_limits(
      out, p, lim, std::max(kCheckStep, out.duration_s() / 2e5), {},
      [&](double time, double s, int kind, int j, double ratio, double) {
        if (time != last_time) close_sample(s), last_time = time;
        if (ratio >= kBinds)
          spans[kind == kPathSpeed ? kKindNames[kind] : joint_limit(j, kKindNames[kind])].on = true;
      });
  close_sample(p.s_m.back());
  const double length = p.s_m.back();
  for (const auto& [name, span] : spans) {
    if (!(span.length > 0)) continue;
    BindingLimit b;
    b.limit = name;
    b.from_m = span.from;
    b.to_m = span.to;
    b.share = span.length / length;
    const auto mid = std::lower_bound(p.s_m.begin(), p.s_m.end(), (span.from + span.to) / 2);
    b.at_m = p.point_m[std::min<std::size_t>(std::size_t(mid - p.s_m.begin()), n - 1)];
    out.binding_.push_back(b);
  }
  std::sort(out.binding_.begin(), out.binding_.end(),
            [](const BindingLimit& a, const BindingLimit& b) { return a.share > b.share; });
  return out;
}

}  // namespace urtrace
