#include "urtrace/path/contour.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "urtrace/error.hpp"
#include "urtrace/path/blend.hpp"
#include "urtrace/path/gcode.hpp"
#include "urtrace/path/timing.hpp"

namespace urtrace {
namespace {

TEST(ContourError, LineIsTheDistanceToTheSegment) {
  const Contour line = make_line(Vec3(0.45, -0.138, 0.3), Vec3(0.45, 0.138, 0.3));
  EXPECT_NEAR(line.length_m(), 0.276, 1e-15);
  for (double s : {0.0, 0.1, 0.276}) EXPECT_NEAR(line.distance(line.point_at(s)), 0, 1e-16);
  // perpendicular offsets of known size, in every direction normal to the line
  for (double d : {1e-6, 1e-3, 0.05}) {
    EXPECT_NEAR(line.distance(Vec3(0.45 + d, 0.0, 0.3)), d, 1e-15);
    EXPECT_NEAR(line.distance(Vec3(0.45, 0.0, 0.3 - d)), d, 1e-15);
    const Vec3 diagonal = Vec3(0.45, 0.01, 0.3) + d * Vec3(1, 0, 1).normalized();
    EXPECT_NEAR(line.distance(diagonal), d, 1e-15);
  }
  // beyond an end the closest point is the end
  EXPECT_NEAR(line.distance(Vec3(0.45 + 0.03, 0.138 + 0.04, 0.3)), 0.05, 1e-15);
}

TEST(ContourError, CircleIsSqrtOfRadialAndNormalOffsets) {
  const Contour c = make_circle(Vec3(0.1, 0, 0.3), 0.4, Vec3(0, 0, 1), 0.0, true);
  EXPECT_NEAR(c.length_m(), 2 * std::numbers::pi * 0.4, 1e-15);
  EXPECT_LT((c.point_at(0) - Vec3(0.5, 0, 0.3)).norm(), 1e-15);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, c.length_m());
  for (int i = 0; i < 1000; ++i) {
    const double s = u(rng);
    const Vec3 p = c.point_at(s);
    EXPECT_NEAR(c.distance(p), 0, 1e-15);
    const Vec3 radial = (p - Vec3(0.1, 0, 0.3)).normalized();
    EXPECT_NEAR(c.distance(p + 1e-4 * radial), 1e-4, 1e-13);
    EXPECT_NEAR(c.distance(p - 2e-3 * radial), 2e-3, 1e-13);
    EXPECT_NEAR(c.distance(p + Vec3(0, 0, 3e-3) + 4e-3 * radial), 5e-3, 1e-13);
  }
  EXPECT_NEAR(c.distance(Vec3(0.1, 0, 0.6)), std::hypot(0.4, 0.3), 1e-15);  // on the axis
}

TEST(Contour, TangentIsTheDerivativeOfThePoint) {
  const Contour c = make_circle(Vec3(0, 0.1, 0.2), 0.3, Vec3(1, 1, 1), 0.7, false);
  const Contour p = make_polyline({Vec3(0.4, 0, 0.3), Vec3(0.5, 0.1, 0.3), Vec3(0.5, 0.2, 0.4)});
  for (const Contour* k : {&c, &p}) {
    for (double f : {0.1, 0.3, 0.8}) {
      const double s = f * k->length_m(), h = 1e-6;
      const Vec3 fd = (k->point_at(s + h) - k->point_at(s - h)) / (2 * h);
      EXPECT_LT((fd - k->tangent_at(s)).norm(), 1e-8);
      EXPECT_NEAR(k->tangent_at(s).norm(), 1, 1e-15);
    }
  }
  EXPECT_NEAR(p.length_m(), std::sqrt(0.02) + std::sqrt(0.02), 1e-15);
  EXPECT_NEAR(p.distance(Vec3(0.5, 0.15, 0.35)), 0, 1e-16);
}

TEST(Contour, BadGeometryIsRejectedNamingTheValue) {
  EXPECT_THROW(make_line(Vec3(1, 2, 3), Vec3(1, 2, 3)), Error);
  try {
    make_circle(Vec3::Zero(), -0.1, Vec3::UnitZ(), 0, true);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::BadInput);
    EXPECT_NE(std::string(e.what()).find("radius_m must be positive"), std::string::npos);
  }
  EXPECT_THROW(make_circle(Vec3::Zero(), 0.1, Vec3::Zero(), 0, true), Error);
  EXPECT_THROW(make_polyline({Vec3::Zero()}), Error);
}

TEST(QuinticTiming, RestsAtBothEndsAndItsDerivativeIsConsistent) {
  const QuinticTiming law{0.276, 2.0};
  EXPECT_EQ(law.s(0), 0);
  EXPECT_NEAR(law.s(2.0), 0.276, 1e-15);
  EXPECT_EQ(law.s_dot(0), 0);
  EXPECT_EQ(law.s_dot(2.0), 0);
  EXPECT_NEAR(law.s_dot(1.0), 15 * 0.276 / (8 * 2.0), 1e-15);  // peak speed 15 L / (8 T)
  for (double t : {0.1, 0.7, 1.3, 1.9}) {
    const double h = 1e-6;
    EXPECT_NEAR((law.s(t + h) - law.s(t - h)) / (2 * h), law.s_dot(t), 1e-9);
  }
}

}  // namespace
}  // namespace urtrace

namespace urtrace {
namespace {

TEST(ContourError, ALongPathsSearchGivesTheNearestOfAllItsPieces) {
  // a zig-zag of 400 moves, every fourth an arc, corners blended by clothoids and arcs: the
  // distance of random points near it and far from it against a search of every piece
  std::string program = "G21 G90 G17\nG0 X0 Y0\nF1200\n";
  for (int i = 1; i <= 400; ++i) {
    char line[80];
    std::snprintf(line, sizeof line, i % 4 ? "G1 X%.3f Y%.3f\n" : "G3 X%.3f Y%.3f R50\n",
                  i % 2 ? 80.0 : 0.0, 0.2 * i);
    program += line;
  }
  std::vector<PathSegment> pieces;
  for (const GcodeMove& m : parse_gcode(program, "zigzag.nc").moves) pieces.push_back(m.segment);
  const std::vector<PathSegment> blended =
      blend_corners(pieces, 0.001, nullptr, BlendShape::Clothoid);
  const Contour c = make_path(blended);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> x(-0.01, 0.09), y(-0.01, 0.09), z(-0.003, 0.003);
  for (int i = 0; i < 400; ++i) {
    // half the points within a millimetre of the path, half anywhere around it
    Vec3 p = i % 2
                 ? Vec3(x(rng), y(rng), z(rng))
                 : Vec3(c.point_at(c.length_m() * (i / 400.0)) + Vec3(z(rng), z(rng), z(rng)) / 3);
    double all = INFINITY;
    for (const PathSegment& g : blended) all = std::min(all, g.distance(p));
    EXPECT_EQ(c.distance(p), all) << "point " << i;
  }
}

}  // namespace
}  // namespace urtrace
