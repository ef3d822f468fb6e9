// Contours from G-code at the size CAM writes them: reading a 1 000-move program, blending its
// corners, one contour-error query on it and its fastest timing (the joint path by IK on the
// timing's grid, then the passes, with and without the jerk bound), next to what a timing of the
// path must pay per sample in the same run (one inverse kinematics solve per point of the path).

#include <cmath>
#include <string>

#include <benchmark/benchmark.h>

#include "urtrace/path/blend.hpp"
#include "urtrace/path/gcode.hpp"
#include "urtrace/path/timing.hpp"
#include "urtrace/robot/kinematics.hpp"
#include "urtrace/sim/reference.hpp"

namespace {

using namespace urtrace;

// a zig-zag of 1 000 moves in an 80 mm square: lines with sharp corners, every fourth an arc
const std::string& program() {
  static const std::string text = [] {
    std::string t = "G21 G90 G17 G94\nG0 X0 Y0\nF1200\n";
    double x = 0, y = 0;
    for (int i = 1; i <= 1000; ++i) {
      const double nx = (i % 2) ? 80.0 : 0.0, ny = y + 0.08;
      char line[96];
      if (i % 4 == 0)
        std::snprintf(line, sizeof line, "G3 X%.3f Y%.3f R%.3f\n", nx, ny, 50.0);
      else
        std::snprintf(line, sizeof line, "G1 X%.3f Y%.3f\n", nx, ny);
      t += line;
      x = nx, y = ny;
    }
    (void)x;
    return t;
  }();
  return text;
}

void BM_ReadGcode1000Moves(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(parse_gcode(program(), "bench.nc"));
}
BENCHMARK(BM_ReadGcode1000Moves)->Unit(benchmark::kMillisecond);

void BM_BlendGcode1000Corners(benchmark::State& state) {
  std::vector<PathSegment> pieces;
  for (const GcodeMove& m : parse_gcode(program(), "bench.nc").moves) pieces.push_back(m.segment);
  for (auto _ : state) benchmark::DoNotOptimize(blend_corners(pieces, 0.001, nullptr));
}
BENCHMARK(BM_BlendGcode1000Corners)->Unit(benchmark::kMillisecond);

// the contour error at one point: today a search over every piece
void BM_ContourDistance1000Pieces(benchmark::State& state) {
  std::vector<PathSegment> pieces;
  for (const GcodeMove& m : parse_gcode(program(), "bench.nc").moves) pieces.push_back(m.segment);
  const Contour c = make_path(blend_corners(pieces, 0.001, nullptr));
  double s = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(c.distance(c.point_at(s) + Vec3(1e-5, 0, 0)));
    s = std::fmod(s + 0.0137, c.length_m());
  }
}
BENCHMARK(BM_ContourDistance1000Pieces)->Unit(benchmark::kMicrosecond);

// a circle of radius 40 mm as CAM writes a fine curve: 1 000 G1 moves of 0.25 mm
const std::string& fine_program() {
  static const std::string text = [] {
    std::string t = "G21 G90 G17 G94\nG0 X40 Y0\nF1200\n";
    for (int i = 1; i <= 1000; ++i) {
      char line[96];
      const double a = 2 * M_PI * i / 1000;
      std::snprintf(line, sizeof line, "G1 X%.4f Y%.4f\n", 40 * std::cos(a), 40 * std::sin(a));
      t += line;
    }
    return t;
  }();
  return text;
}

// a program placed in front of the arm (its origin at (0.4, −0.04, 0.3) m; the fine one's at
// (0.45, 0, 0.3)), corners blended by clothoids within 1 mm (the fine one's within 0.01 mm)
Contour placed_program(bool fine = false) {
  std::vector<PathSegment> pieces;
  const Vec3 origin = fine ? Vec3(0.45, 0, 0.30) : Vec3(0.40, -0.04, 0.30);
  for (const GcodeMove& m : parse_gcode(fine ? fine_program() : program(), "bench.nc").moves) {
    PathSegment g = m.segment;
    g.from += origin, g.to += origin, g.center += origin;
    pieces.push_back(g);
  }
  return make_path(blend_corners(pieces, fine ? 1e-5 : 0.001, nullptr, BlendShape::Clothoid));
}

// the joint path on the timing's grid: one IK solve and two Jacobians per grid point; arg 0 the
// 81 m zig-zag, arg 1 the 0.25 m fine circle
void BM_FastestGridIk1000Moves(benchmark::State& state) {
  const Contour c = placed_program(state.range(0));
  const RobotModel& robot = robot_model("ur5");
  const Mat3 down = rotation_from_rpy(Vec3(M_PI, 0, 0));
  std::size_t points = 0;
  for (auto _ : state) {
    const PathDerivatives p = contour_path_derivatives(robot, c, down, std::nullopt);
    points = p.s_m.size();
    benchmark::DoNotOptimize(p);
  }
  state.counters["grid_points"] = double(points);
  state.counters["path_m"] = c.length_m();
}
BENCHMARK(BM_FastestGridIk1000Moves)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(3);

// the passes on that grid: speed and acceleration (first arg 0), and with the jerk bound (1);
// the zig-zag (second arg 0) or the fine circle (1)
void BM_FastestPasses1000Moves(benchmark::State& state) {
  const Contour c = placed_program(state.range(1));
  const PathDerivatives p = contour_path_derivatives(
      robot_model("ur5"), c, rotation_from_rpy(Vec3(M_PI, 0, 0)), std::nullopt);
  TimingLimits lim;
  lim.speed_rad_s = 0.8 * robot_model("ur5").speed_max;
  lim.accel_rad_s2 = Joints::Constant(4);
  if (state.range(0)) lim.jerk_rad_s3 = Joints::Constant(80);
  double duration = 0;
  int rounds = 0;
  for (auto _ : state) {
    const TabulatedTiming t = time_optimal_timing(p, lim);
    duration = t.duration_s(), rounds = t.rounds();
    benchmark::DoNotOptimize(duration);
  }
  state.counters["duration_s"] = duration;
  state.counters["rounds"] = rounds;
}
BENCHMARK(BM_FastestPasses1000Moves)
    ->Args({0, 0})
    ->Args({1, 0})
    ->Args({0, 1})
    ->Args({1, 1})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

// the baseline: the IK a timing pays for 1 000 points of a path on the table in front of the arm
void BM_Ik1000PathPoints(benchmark::State& state) {
  const RobotModel& robot = robot_model("ur5");
  std::vector<Pose> poses(1000);
  for (int i = 0; i < 1000; ++i) {
    poses[std::size_t(i)].p = Vec3(0.40 + 0.08 * (i % 2), -0.05 + 0.00008 * i, 0.30);
    poses[std::size_t(i)].R = rotation_from_rpy(Vec3(M_PI, 0, 0));
  }
  for (auto _ : state) {
    Joints seed = Joints(0, -1.2, 1.5, -1.9, -1.57, 0);
    for (const Pose& p : poses) {
      IkOptions o;
      o.seed = seed;
      const IkResult r = inverse_kinematics(robot, p, o);
      if (!r.solutions.empty()) seed = r.solutions[0].q;
      benchmark::DoNotOptimize(seed);
    }
  }
}
BENCHMARK(BM_Ik1000PathPoints)->Unit(benchmark::kMillisecond);

}  // namespace
