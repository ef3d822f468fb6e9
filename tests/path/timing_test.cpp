// The time-optimal timing against what the code did not compute: the trapezoid and triangle of a
// straight joint move (closed forms), the speed of a circle under an acceleration bound,
// v = √(a·r), an independent dynamic programme over (s, ṡ²) on a curved joint path, and the
// timed signal's own speeds and accelerations sampled in time.

#include "urtrace/path/timing.hpp"

#include <cmath>
#include <cstdio>
#include <functional>

#include <gtest/gtest.h>

#include "urtrace/error.hpp"

namespace urtrace {
namespace {

// q(s), q'(s), q''(s) of a joint path given in closed form
struct JointPath {
  std::function<Joints(double)> q, dq, ddq;
};

PathDerivatives sample(const JointPath& f, double length, int cells) {
  PathDerivatives p;
  for (int k = 0; k <= cells; ++k) {
    const double s = length * k / cells;
    p.s_m.push_back(s);
    p.point_m.push_back(Vec3(s, 0, 0));
    if (k < cells) {
      const double e = length * (k + 1) / cells;
      p.dq_begin.push_back(f.dq(s)), p.ddq_begin.push_back(f.ddq(s));
      p.dq_end.push_back(f.dq(e)), p.ddq_end.push_back(f.ddq(e));
    }
  }
  return p;
}

JointPath straight() {
  JointPath f;
  f.q = [](double s) { return Joints(s * Joints::Unit(0)); };
  f.dq = [](double) { return Joints(Joints::Unit(0)); };
  f.ddq = [](double) { return Joints(Joints::Zero()); };
  return f;
}

TimingLimits limits(double v, double a) {
  TimingLimits lim;
  lim.speed_rad_s = Joints::Constant(v);
  lim.accel_rad_s2 = Joints::Constant(a);
  return lim;
}

// the largest |q̇_j|/v_j and |q̈_j|/a_j of the timed path sampled every dt (q̇ = q'ṡ and
// q̈ = q' s̈ + q'' ṡ² from the closed form at the timing's s(t))
std::pair<double, double> worst_ratios(const TabulatedTiming& t, const JointPath& f,
                                       const TimingLimits& lim, double dt) {
  double v = 0, a = 0;
  for (double time = dt / 2; time < t.duration_s(); time += dt) {
    const double s = t.s(time), sd = t.s_dot(time), sdd = t.s_ddot(time);
    const Joints dq = f.dq(s) * sd, ddq = f.dq(s) * sdd + f.ddq(s) * sd * sd;
    for (int j = 0; j < 6; ++j) {
      v = std::max(v, std::abs(dq[j]) / lim.speed_rad_s[j]);
      a = std::max(a, std::abs(ddq[j]) / lim.accel_rad_s2[j]);
    }
  }
  return {v, a};
}

TEST(FastestTiming, AStraightMoveIsTheTrapezoidAndTheTriangle) {
  // L = 3, v = 1, a = 2: accelerate for 0.5 s over 0.25 m, cruise, brake: T = L/v + v/a = 3.5 s
  const TimingLimits lim = limits(1, 2);
  const TabulatedTiming trapezoid = time_optimal_timing(sample(straight(), 3, 3000), lim);
  EXPECT_NEAR(trapezoid.duration_s(), 3.5, 1e-3);
  EXPECT_NEAR(trapezoid.s_dot(1.75), 1.0, 1e-9);  // cruising
  EXPECT_NEAR(trapezoid.s_ddot(0.2), 2.0, 1e-9);  // accelerating at the bound
  EXPECT_NEAR(trapezoid.s(0.5), 0.25, 1e-3);      // the acceleration's end
  // L = 0.25 < v²/a: a triangle, T = 2√(L/a), its peak √(2a·L/2) = 0.71 rad/s < v at L/2
  const TabulatedTiming triangle = time_optimal_timing(sample(straight(), 0.25, 2500), lim);
  EXPECT_NEAR(triangle.duration_s(), 2 * std::sqrt(0.25 / 2), 1e-3);
  EXPECT_NEAR(triangle.s_dot(triangle.duration_s() / 2), std::sqrt(2 * 2 * 0.125), 2e-3);
  // the reversed move (q' = −1) gives the same timing: the bounds are symmetric
  JointPath back = straight();
  back.dq = [](double) { return Joints(-Joints::Unit(0)); };
  EXPECT_NEAR(time_optimal_timing(sample(back, 3, 3000), lim).duration_s(), 3.5, 1e-3);
}

TEST(FastestTiming, AJerkBoundAveragesTheTrapezoidOverTwoAccelerationsOverTheJerk) {
  // v = 1, a = 2, j = 8: the window w = 2a/j = 0.5 s lengthens the 3.5 s trapezoid by w, its
  // accelerations ramp over w (jerk a/w = 4 ≤ 8), its top speed and acceleration unchanged
  TimingLimits lim = limits(1, 2);
  lim.jerk_rad_s3 = Joints::Constant(8);
  const TabulatedTiming t = time_optimal_timing(sample(straight(), 3, 3000), lim);
  EXPECT_NEAR(t.window_s(), 0.5, 1e-12);
  EXPECT_NEAR(t.duration_s(), 4.0, 1e-3);
  EXPECT_NEAR(t.unbounded_jerk_duration_s(), 3.5, 1e-3);
  double jerk = 0, accel = 0, speed = 0;
  for (double time = 0; time < t.duration_s(); time += 1e-4) {
    jerk = std::max(jerk, std::abs(t.s_dddot(time)));
    accel = std::max(accel, std::abs(t.s_ddot(time)));
    speed = std::max(speed, t.s_dot(time));
  }
  EXPECT_NEAR(jerk, 4.0, 1e-6);
  EXPECT_NEAR(accel, 2.0, 1e-6);
  EXPECT_NEAR(speed, 1.0, 1e-6);
  // s(t) is the mean of the unaveraged law over the window: at its end, the contour's end
  EXPECT_NEAR(t.s(t.duration_s() - 1e-9), 3.0, 1e-6);
  // by finite differences of s(t) itself, at 1 kHz
  const double h = 1e-3;
  double fd = 0;
  for (double time = 2 * h; time < t.duration_s() - 2 * h; time += h)
    fd = std::max(fd,
                  std::abs(t.s(time + 2 * h) - 3 * t.s(time + h) + 3 * t.s(time) - t.s(time - h)) /
                      (h * h * h));
  EXPECT_LE(fd, 4.0 * 1.01);
}

TEST(FastestTiming, ACircleUnderAnAccelerationBoundRunsAtTheSquareRootOfARadius) {
  // q0, q1 on a circle of radius r in joint space: centripetal q̈ of |v²/r| along the radius.
  // Where the radius points along q0 (angle 0, π) the whole of it falls on one joint, so the
  // speed there is at most √(a·r); at 45° each joint carries 1/√2 of it
  const double r = 0.5, a = 2;
  JointPath f;
  f.q = [&](double s) {
    Joints q = Joints::Zero();
    q[0] = r * std::cos(s / r), q[1] = r * std::sin(s / r);
    return q;
  };
  f.dq = [&](double s) {
    Joints q = Joints::Zero();
    q[0] = -std::sin(s / r), q[1] = std::cos(s / r);
    return q;
  };
  f.ddq = [&](double s) {
    Joints q = Joints::Zero();
    q[0] = -std::cos(s / r) / r, q[1] = -std::sin(s / r) / r;
    return q;
  };
  // three turns from angle 0; speed unbounded so only the acceleration binds
  const double length = 3 * 2 * std::acos(-1.0) * r;
  const TimingLimits lim = limits(INFINITY, a);
  const PathDerivatives p = sample(f, length, 30000);
  const TabulatedTiming t = time_optimal_timing(p, lim);
  // the speed at the second turn's start (angle 2π) is the closed form
  const auto speed_at = [&](double s) {
    const auto it = std::lower_bound(t.s_m().begin(), t.s_m().end(), s);
    return std::sqrt(t.speed_sq()[std::size_t(it - t.s_m().begin())]);
  };
  EXPECT_NEAR(speed_at(2 * std::acos(-1.0) * r), std::sqrt(a * r), 2e-3 * std::sqrt(a * r));
  EXPECT_NEAR(speed_at(4 * std::acos(-1.0) * r), std::sqrt(a * r), 2e-3 * std::sqrt(a * r));
  // and it goes faster between (the bound falls on two joints there)
  EXPECT_GT(speed_at(2.25 * std::acos(-1.0) * r), 1.05 * std::sqrt(a * r));
  const auto [v, acc] = worst_ratios(t, f, lim, 1e-4);
  EXPECT_LE(acc, 1.001);
  EXPECT_GT(acc, 0.99);
}

// q = (0.3 sin 3s, s, 0.2 s², 0, 0, 0) on s ∈ [0, 2]
JointPath curved() {
  JointPath f;
  f.q = [](double s) {
    Joints q = Joints::Zero();
    q[0] = 0.3 * std::sin(3 * s), q[1] = s, q[2] = 0.2 * s * s;
    return q;
  };
  f.dq = [](double s) {
    Joints q = Joints::Zero();
    q[0] = 0.9 * std::cos(3 * s), q[1] = 1, q[2] = 0.4 * s;
    return q;
  };
  f.ddq = [](double s) {
    Joints q = Joints::Zero();
    q[0] = -2.7 * std::sin(3 * s), q[1] = 0, q[2] = 0.4;
    return q;
  };
  return f;
}

TimingLimits curved_limits() {
  TimingLimits lim;
  lim.speed_rad_s << 1.0, 1.2, 0.7, 1, 1, 1;
  lim.accel_rad_s2 << 2.0, 3.0, 1.5, 1, 1, 1;
  return lim;
}

// Minimum time from rest to rest by dynamic programming over stations s_k (K + 1) and levels of
// x = ṡ² (X + 1 from 0 to x_top): a step from level i to level j is allowed when u = Δx/(2Δs)
// keeps every joint's acceleration within its bound at both stations and both x within the speed
// bounds; it costs 2Δs/(√x_i + √x_j).
double dynamic_programme(const JointPath& f, const TimingLimits& lim, double length, int K, int X) {
  const double ds = length / K;
  // x_top: the largest speed bound of any station (no x above it is ever allowed)
  double x_top = 0;
  std::vector<double> x_max(K + 1);
  for (int k = 0; k <= K; ++k) {
    const Joints dq = f.dq(k * ds);
    double m = INFINITY;
    for (int j = 0; j < 6; ++j)
      if (std::abs(dq[j]) > 0) m = std::min(m, std::pow(lim.speed_rad_s[j] / dq[j], 2));
    x_max[k] = m;
    x_top = std::max(x_top, m);
  }
  auto ok = [&](int k, double x, double u) {
    if (x > x_max[k] * (1 + 1e-12)) return false;
    const Joints acc = f.dq(k * ds) * u + f.ddq(k * ds) * x;
    for (int j = 0; j < 6; ++j)
      if (std::abs(acc[j]) > lim.accel_rad_s2[j] * (1 + 1e-12)) return false;
    return true;
  };
  // |u| is bounded by the joint that moves most: steps beyond it are never allowed
  double u_top = 0;
  for (int k = 0; k <= K; ++k) {
    const Joints dq = f.dq(k * ds), ddq = f.ddq(k * ds);
    double u = INFINITY;
    for (int j = 0; j < 6; ++j)
      if (std::abs(dq[j]) > 1e-3)
        u = std::min(u, (lim.accel_rad_s2[j] + std::abs(ddq[j]) * x_top) / std::abs(dq[j]));
    u_top = std::max(u_top, u);
  }
  const int window = static_cast<int>(std::ceil(2 * ds * u_top / (x_top / X))) + 1;
  std::vector<double> cost(X + 1, INFINITY), next(X + 1);
  cost[0] = 0;
  for (int k = 0; k < K; ++k) {
    std::fill(next.begin(), next.end(), INFINITY);
    for (int i = 0; i <= X; ++i) {
      if (!std::isfinite(cost[i])) continue;
      const double xi = x_top * i / X;
      for (int j = std::max(0, i - window); j <= std::min(X, i + window); ++j) {
        if (i == 0 && j == 0) continue;
        const double xj = x_top * j / X, u = (xj - xi) / (2 * ds);
        if (!ok(k, xi, u) || !ok(k + 1, xj, u)) continue;
        next[j] = std::min(next[j], cost[i] + 2 * ds / (std::sqrt(xi) + std::sqrt(xj)));
      }
    }
    std::swap(cost, next);
  }
  return cost[0];
}

TEST(FastestTiming, ACurvedJointPathIsWithinTwoPercentOfADynamicProgramme) {
  const JointPath f = curved();
  const TimingLimits lim = curved_limits();
  const TabulatedTiming t = time_optimal_timing(sample(f, 2, 4000), lim);
  const double dp = dynamic_programme(f, lim, 2, 200, 1500);
  ASSERT_TRUE(std::isfinite(dp));
  // the programme's grid can only be slower than the optimum, by its coarseness (it gives
  // 2.6314 s on 200 × 300, 2.5980 s on 200 × 1 500, 2.5962 s on 400 × 3 000)
  EXPECT_NEAR(t.duration_s(), dp, 0.01 * dp);
  std::printf("fastest %.4f s, dynamic programme %.4f s\n", t.duration_s(), dp);
  EXPECT_LT(t.duration_s(), dp * 1.0001);
  // every limit held on the timed signal sampled every 0.1 ms, and some reached
  const auto [v, a] = worst_ratios(t, f, lim, 1e-4);
  EXPECT_LE(v, 1.0 + 1e-6);
  EXPECT_LE(a, 1.005);
  EXPECT_GT(std::max(v, a), 0.999);
  // the same path run backwards: the mirrored problem, the same optimum
  JointPath b;
  b.dq = [&](double s) { return Joints(-f.dq(2 - s)); };
  b.ddq = [&](double s) { return f.ddq(2 - s); };
  EXPECT_NEAR(time_optimal_timing(sample(b, 2, 4000), lim).duration_s(), t.duration_s(),
              1e-3 * t.duration_s());
}

TEST(FastestTiming, StretchingScalesSpeedAndAccelerationAndRefusesToShorten) {
  const JointPath f = curved();
  const TabulatedTiming t = time_optimal_timing(sample(f, 2, 2000), curved_limits());
  const TabulatedTiming slow = t.stretched(2 * t.duration_s());
  EXPECT_DOUBLE_EQ(slow.duration_s(), 2 * t.duration_s());
  EXPECT_DOUBLE_EQ(slow.optimal_duration_s(), t.duration_s());
  for (double time : {0.1, 0.7, 1.3}) {
    EXPECT_NEAR(slow.s(2 * time), t.s(time), 1e-12);
    EXPECT_NEAR(slow.s_dot(2 * time), t.s_dot(time) / 2, 1e-12);
    EXPECT_NEAR(slow.s_ddot(2 * time), t.s_ddot(time) / 4, 1e-12);
  }
  EXPECT_THROW((void)t.stretched(0.9 * t.duration_s()), Error);
}

TEST(FastestTiming, ASharpCornerIsPassedAtRest) {
  // q' turns from joint 1 to joint 2 at s = 1: no speed but rest keeps q̈ bounded there
  JointPath f;
  f.dq = [](double s) { return Joints(s < 1 ? Joints::Unit(0) : Joints::Unit(1)); };
  f.ddq = [](double) { return Joints(Joints::Zero()); };
  PathDerivatives p = sample(f, 2, 2000);
  for (std::size_t k = 0; k + 1 < p.s_m.size(); ++k) p.dq_end[k] = p.dq_begin[k];
  const TabulatedTiming t = time_optimal_timing(p, limits(1, 2));
  EXPECT_EQ(t.speed_sq()[1000], 0.0);
  // two trapezoids of 1 rad: 2 × (1/1 + 1/2) s
  EXPECT_NEAR(t.duration_s(), 3.0, 2e-3);
  EXPECT_EQ(t.binding().front().limit.rfind("joint", 0), 0u);
}

TEST(FastestTiming, AMalformedGridOrAnUnboundedSpeedIsRefused) {
  PathDerivatives p = sample(straight(), 1, 10);
  p.s_m[5] = p.s_m[4];
  EXPECT_THROW((void)time_optimal_timing(p, limits(1, 2)), Error);
  EXPECT_THROW((void)time_optimal_timing(sample(straight(), 1, 10), TimingLimits{}), Error);
}

}  // namespace
}  // namespace urtrace
