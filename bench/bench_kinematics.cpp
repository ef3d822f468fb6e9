// Per-call cost of urtrace's closed-form kinematics next to MuJoCo's mj_kinematics on the same
// generated model, and of the inverse kinematics next to its previous implementation, in one run;
// a randomised FK -> IK round trip over 10^6 configurations inside the joint limits.

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "ik_previous.hpp"
#include "urtrace/robot/kinematics.hpp"
#include "urtrace/robot/mjcf.hpp"

namespace {

using namespace urtrace;

std::vector<Joints> random_configurations(int n) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-3.14, 3.14);
  std::vector<Joints> qs(n);
  for (auto& q : qs)
    for (int j = 0; j < 6; ++j) q[j] = u(rng);
  return qs;
}

const std::vector<Joints>& configurations() {
  static const std::vector<Joints> qs = random_configurations(1024);
  return qs;
}

void BM_ForwardKinematics(benchmark::State& state) {
  const RobotModel& robot = robot_model("ur5");
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(forward_kinematics(robot, configurations()[i++ & 1023]));
  }
}
BENCHMARK(BM_ForwardKinematics);

const std::vector<Pose>& poses() {
  static const std::vector<Pose> ps = [] {
    std::vector<Pose> v;
    for (const auto& q : configurations()) v.push_back(forward_kinematics(robot_model("ur5"), q));
    return v;
  }();
  return ps;
}

void BM_InverseKinematicsAllSolutions(benchmark::State& state) {
  const RobotModel& robot = robot_model("ur5");
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(inverse_kinematics(robot, poses()[i++ & 1023]));
  }
}
BENCHMARK(BM_InverseKinematicsAllSolutions);

// the same poses through the implementation this one replaced (bench/ik_previous.cpp)
void BM_InverseKinematicsAllSolutionsPrevious(benchmark::State& state) {
  const RobotModel& robot = robot_model("ur5");
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(bench::previous_inverse_kinematics(robot, poses()[i++ & 1023]));
  }
}
BENCHMARK(BM_InverseKinematicsAllSolutionsPrevious);

// with a seed, as the reference builder calls it: sorted by distance, equivalents inside limits
void BM_InverseKinematicsSeeded(benchmark::State& state) {
  const RobotModel& robot = robot_model("ur5");
  IkOptions options;
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i++ & 1023;
    options.seed = configurations()[(k + 1) & 1023];
    benchmark::DoNotOptimize(inverse_kinematics(robot, poses()[k], options));
  }
}
BENCHMARK(BM_InverseKinematicsSeeded);

double angle_gap(const Joints& a, const Joints& b) {
  double gap = 0;
  for (int j = 0; j < 6; ++j) gap = std::max(gap, std::abs(wrap_angle(a[j] - b[j])));
  return gap;
}

std::vector<Joints> configurations_within_limits(const RobotModel& robot, int n,
                                                 std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<Joints> qs(n);
  for (auto& q : qs)
    for (int j = 0; j < 6; ++j)
      q[j] = std::uniform_real_distribution<double>(robot.q_min[j], robot.q_max[j])(rng);
  return qs;
}

// 10^6 random configurations inside the UR5's limits: FK -> all IK solutions. A miss is a
// configuration none of whose solutions equals it (mod 2π, 1e-6 rad); every solution's FK must
// reproduce the pose. Misses are counted by the singular set they lie near.
void BM_InverseKinematicsRoundTrip(benchmark::State& state) {
  const RobotModel& robot = robot_model("ur5");
  const int n = 1000000;
  const std::vector<Joints> qs = configurations_within_limits(robot, n, 20261215);
  double worst_p = 0, worst_r = 0, worst_gap = 0;
  long misses = 0, misses_singular = 0, unreachable = 0, singular = 0, solutions = 0;
  long near_wrist = 0, near_elbow = 0, near_shoulder = 0;
  Singularity worst_r_at;  // how close the configuration with the worst rotation error is
  for (auto _ : state) {
    for (const Joints& q : qs) {
      const Pose pose = forward_kinematics(robot, q);
      const IkResult ik = inverse_kinematics(robot, pose);
      if (ik.status == IkStatus::Unreachable) {
        ++unreachable;
        continue;
      }
      singular += ik.status == IkStatus::Singular;
      solutions += ik.count;
      double best = INFINITY;
      for (const IkSolution& s : ik) {
        const Pose back = forward_kinematics(robot, s.q);
        worst_p = std::max(worst_p, (back.p - pose.p).cwiseAbs().maxCoeff());
        const double err_r = (back.R - pose.R).cwiseAbs().maxCoeff();
        if (err_r > worst_r) {
          worst_r = err_r;
          worst_r_at = classify_singularity(robot, q);
        }
        best = std::min(best, angle_gap(s.q, q));
      }
      worst_gap = std::max(worst_gap, best);
      // the singular sets where the closed form loses conditioning (reference/ur5.md §2)
      const Singularity near = classify_singularity(robot, q, 1e-6);
      near_wrist += near.wrist;
      near_elbow += near.elbow;
      near_shoulder += near.shoulder;
      if (best > 1e-6) {
        ++misses;
        misses_singular += near.any();
      }
    }
  }
  state.counters["configurations"] = n;
  state.counters["misses"] = double(misses);
  state.counters["misses_near_singular"] = double(misses_singular);
  state.counters["unreachable"] = double(unreachable);
  state.counters["singular_status"] = double(singular);
  state.counters["near_wrist_1e-6"] = double(near_wrist);
  state.counters["near_elbow_1e-6"] = double(near_elbow);
  state.counters["near_shoulder_1e-6"] = double(near_shoulder);
  state.counters["mean_solutions"] = double(solutions) / n;
  state.counters["worst_position_m"] = worst_p;
  state.counters["worst_rotation"] = worst_r;
  state.counters["worst_generator_gap_rad"] = worst_gap;
  state.counters["worst_rotation_at_sin_q5"] = std::abs(worst_r_at.sin_q5);
  state.counters["worst_rotation_at_sin_q3"] = std::abs(worst_r_at.sin_q3);
  state.counters["worst_rotation_at_shoulder_m"] = std::abs(worst_r_at.shoulder_m);
}
BENCHMARK(BM_InverseKinematicsRoundTrip)->Iterations(1)->Repetitions(1)->Unit(benchmark::kSecond);

// configurations exactly on the three singular sets (reference/ur5.md §2), 10^5 each. On the
// wrist set (q5 = 0 or π) axis 6 lines up with axes 2-4 and the arm has a one-parameter self
// motion: without a seed q6 = 0 picks one member (the generator comes back only if its q6 is 0,
// and that member may be out of reach: counted as unreachable), with the generator as seed q6 is
// taken from it and the generator must come back. On the elbow (q3 = 0) and shoulder sets two
// branches merge and the closed form's acos loses half its digits.
void BM_InverseKinematicsSingularSets(benchmark::State& state) {
  const RobotModel& robot = robot_model("ur5");
  const int n = 100000;
  std::mt19937_64 rng(20261216);
  std::uniform_real_distribution<double> u(-std::numbers::pi, std::numbers::pi);
  long wrist_strict = 0, wrist_unreachable = 0, wrist_seeded_misses = 0, elbow_misses = 0,
       shoulder_misses = 0, unreachable = 0;
  double worst_p = 0, worst_r = 0, worst_elbow_gap = 0, worst_shoulder_gap = 0;
  const auto check = [&](const Joints& q, const IkOptions& o, const auto& equal) {
    const Pose pose = forward_kinematics(robot, q);
    const IkResult ik = inverse_kinematics(robot, pose, o);
    if (ik.status == IkStatus::Unreachable) ++unreachable;
    bool hit = false;
    for (const IkSolution& s : ik) {
      const Pose back = forward_kinematics(robot, s.q);
      worst_p = std::max(worst_p, (back.p - pose.p).cwiseAbs().maxCoeff());
      worst_r = std::max(worst_r, (back.R - pose.R).cwiseAbs().maxCoeff());
      hit |= equal(s.q);
    }
    return hit;
  };
  for (auto _ : state) {
    for (int t = 0; t < n; ++t) {
      Joints q;
      for (int j = 0; j < 6; ++j) q[j] = u(rng);
      // wrist: q5 = 0 or π
      Joints w = q;
      w[4] = t % 2 == 0 ? 0.0 : std::numbers::pi;
      const long before = unreachable;
      wrist_strict += !check(w, {}, [&](const Joints& s) { return angle_gap(s, w) < 1e-6; });
      wrist_unreachable += unreachable - before;
      unreachable = before;
      IkOptions seeded;
      seeded.seed = w;
      wrist_seeded_misses +=
          !check(w, seeded, [&](const Joints& s) { return angle_gap(s, w) < 1e-6; });
      // elbow: q3 = 0
      Joints e = q;
      e[2] = 0;
      double gap = INFINITY;
      elbow_misses += !check(e, {}, [&](const Joints& s) {
        gap = std::min(gap, angle_gap(s, e));
        return angle_gap(s, e) < 1e-6;
      });
      worst_elbow_gap = std::max(worst_elbow_gap, gap);
      // shoulder: q4 chosen so that a2 c2 + a3 c23 + d5 s234 = 0
      Joints sh = q;
      const double c = robot.a[1] * std::cos(q[1]) + robot.a[2] * std::cos(q[1] + q[2]);
      if (std::abs(c) > robot.d[4]) continue;  // no q4 puts this arm on the shoulder set
      sh[3] = std::asin(-c / robot.d[4]) - q[1] - q[2];
      gap = INFINITY;
      shoulder_misses += !check(sh, {}, [&](const Joints& s) {
        gap = std::min(gap, angle_gap(s, sh));
        return angle_gap(s, sh) < 1e-6;
      });
      worst_shoulder_gap = std::max(worst_shoulder_gap, gap);
    }
  }
  state.counters["per_set"] = n;
  state.counters["wrist_generator_not_returned"] = double(wrist_strict);
  state.counters["wrist_unseeded_unreachable"] = double(wrist_unreachable);
  state.counters["wrist_seeded_misses"] = double(wrist_seeded_misses);
  state.counters["elbow_misses"] = double(elbow_misses);
  state.counters["elbow_worst_gap_rad"] = worst_elbow_gap;
  state.counters["shoulder_misses"] = double(shoulder_misses);
  state.counters["shoulder_worst_gap_rad"] = worst_shoulder_gap;
  state.counters["unreachable"] = double(unreachable);
  state.counters["worst_position_m"] = worst_p;
  state.counters["worst_rotation"] = worst_r;
}
BENCHMARK(BM_InverseKinematicsSingularSets)
    ->Iterations(1)
    ->Repetitions(1)
    ->Unit(benchmark::kSecond);

// the same 10^6 poses through the previous implementation: the same solutions (count, angles to
// 1e-9 rad mod 2π, order) and the same branch labels, and the previous round-trip errors
void BM_InverseKinematicsMatchesPrevious(benchmark::State& state) {
  const RobotModel& robot = robot_model("ur5");
  const int n = 1000000;
  const std::vector<Joints> qs = configurations_within_limits(robot, n, 20261215);
  long count_differs = 0, angles_differ = 0, labels_differ = 0, status_differs = 0;
  double worst = 0, worst_p = 0, worst_r = 0;  // round-trip errors of the previous IK
  for (auto _ : state) {
    for (const Joints& q : qs) {
      const Pose pose = forward_kinematics(robot, q);
      const IkResult a = inverse_kinematics(robot, pose);
      const IkResult b = bench::previous_inverse_kinematics(robot, pose);
      for (const IkSolution& s : b) {
        const Pose back = forward_kinematics(robot, s.q);
        worst_p = std::max(worst_p, (back.p - pose.p).cwiseAbs().maxCoeff());
        worst_r = std::max(worst_r, (back.R - pose.R).cwiseAbs().maxCoeff());
      }
      status_differs += a.status != b.status;
      if (a.count != b.count) {
        ++count_differs;
        continue;
      }
      bool angles = false, labels = false;
      for (int i = 0; i < a.count; ++i) {
        const double gap = angle_gap(a.solutions[i].q, b.solutions[i].q);
        worst = std::max(worst, gap);
        angles |= gap > 1e-9;
        labels |= a.solutions[i].branch.label() != b.solutions[i].branch.label();
      }
      angles_differ += angles;
      labels_differ += labels;
    }
  }
  state.counters["configurations"] = n;
  state.counters["status_differs"] = double(status_differs);
  state.counters["count_differs"] = double(count_differs);
  state.counters["angles_differ"] = double(angles_differ);
  state.counters["labels_differ"] = double(labels_differ);
  state.counters["worst_angle_difference_rad"] = worst;
  state.counters["previous_worst_position_m"] = worst_p;
  state.counters["previous_worst_rotation"] = worst_r;
}
BENCHMARK(BM_InverseKinematicsMatchesPrevious)
    ->Iterations(1)
    ->Repetitions(1)
    ->Unit(benchmark::kSecond);

void BM_Jacobian(benchmark::State& state) {
  const RobotModel& robot = robot_model("ur5");
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(geometric_jacobian(robot, configurations()[i++ & 1023]));
  }
}
BENCHMARK(BM_Jacobian);

void BM_MuJoCoKinematics(benchmark::State& state) {
  const MjModelPtr m = load_robot(robot_model("ur5"));
  const MjDataPtr d = make_data(*m);
  std::size_t i = 0;
  for (auto _ : state) {
    const Joints& q = configurations()[i++ & 1023];
    for (int j = 0; j < 6; ++j) d->qpos[j] = q[j];
    mj_kinematics(m.get(), d.get());
    benchmark::DoNotOptimize(d->site_xpos[0]);
  }
}
BENCHMARK(BM_MuJoCoKinematics);

}  // namespace
