// Contours from G-code at the size CAM writes them: reading a 1 000-move program, blending its
// corners and one contour-error query on it, next to what a timing of the path must pay per
// sample in the same run (one inverse kinematics solve per point of the path).

#include <cmath>
#include <string>

#include <benchmark/benchmark.h>

#include "urtrace/path/blend.hpp"
#include "urtrace/path/gcode.hpp"
#include "urtrace/robot/kinematics.hpp"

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
