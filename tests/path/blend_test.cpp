// Corner blending against what it must reach, computed here and not by the blender: each
// corner's distance from the blended path (Contour::distance, an exact closest-point distance),
// the blended path's distance from the polyline it rounds (sampled), the lengths from the fillet's
// closed forms, tangents continuous at every joint, and the mirrored turn.

#include "urtrace/path/blend.hpp"

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "urtrace/error.hpp"
#include "urtrace/scenario/scenario.hpp"
#include "urtrace/scenario/track.hpp"

namespace urtrace {
namespace {

constexpr double kPi = std::numbers::pi;

// the largest distance of the blended path (sampled every 0.1 mm) from the original polyline
double max_distance_from(const Contour& blended, const Contour& original) {
  double worst = 0;
  for (double s = 0; s <= blended.length_m(); s += 1e-4)
    worst = std::max(worst, original.distance(blended.point_at(s)));
  return worst;
}

// the largest jump of the unit tangent across the joints of a path's pieces
double tangent_jump(const std::vector<PathSegment>& pieces) {
  double worst = 0;
  for (std::size_t i = 0; i + 1 < pieces.size(); ++i)
    worst = std::max(worst, (pieces[i].tangent(1) - pieces[i + 1].tangent(0)).norm());
  return worst;
}

TEST(Blend, ARightAngleCornerLeavesTheCornerByTheTolerance) {
  const std::vector<Vec3> points{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}};
  std::vector<CornerBlend> report;
  const auto pieces = blend_corners(polyline_pieces(points), 0.01, &report);
  ASSERT_EQ(report.size(), 1u);
  const double r = 0.01 / (std::sqrt(2.0) - 1);  // tol / (1/cos 45° - 1)
  EXPECT_NEAR(report[0].radius_m, r, 1e-15);
  EXPECT_NEAR(report[0].deviation_m, 0.01, 1e-15);
  EXPECT_NEAR(report[0].turn_rad, kPi / 2, 1e-15);
  EXPECT_STREQ(report[0].status, "blended");
  EXPECT_FALSE(report[0].shrunk);
  const Contour c = make_path(pieces);
  EXPECT_NEAR(c.distance(Vec3(1, 0, 0)), 0.01, 1e-14);  // the corner, off the path by tol
  EXPECT_NEAR(c.length_m(), 2 - 2 * r + r * kPi / 2, 1e-14);
  EXPECT_LT(tangent_jump(pieces), 1e-12);
  EXPECT_LE(max_distance_from(c, make_polyline(points)), 0.01 + 1e-12);
  // the arc's middle: on the bisector, r/cos45 - r from the corner
  const Vec3 mid = c.point_at(c.length_m() / 2);
  EXPECT_NEAR((mid - Vec3(1, 0, 0)).norm(), 0.01, 1e-14);
}

TEST(Blend, TheMirroredTurnGivesTheSameBlend) {
  std::vector<CornerBlend> left, right;
  blend_corners(polyline_pieces({{0, 0, 0}, {1, 0, 0}, {1.3, 0.4, 0}}), 0.005, &left);
  blend_corners(polyline_pieces({{0, 0, 0}, {1, 0, 0}, {1.3, -0.4, 0}}), 0.005, &right);
  ASSERT_EQ(left.size(), 1u);
  ASSERT_EQ(right.size(), 1u);
  EXPECT_NEAR(left[0].radius_m, right[0].radius_m, 1e-15);
  EXPECT_NEAR(left[0].length_m, right[0].length_m, 1e-15);
  // a turn of atan(4/3): r = tol / (1/cos(θ/2) - 1)
  const double turn = std::atan2(0.4, 0.3);
  EXPECT_NEAR(left[0].turn_rad, turn, 1e-14);
  EXPECT_NEAR(left[0].radius_m, 0.005 / (1 / std::cos(turn / 2) - 1), 1e-14);
}

// the Fresnel integrals ∫₀¹ cos, sin(θτ²/2) dτ by Simpson's rule on 200 000 intervals, apart
// from the quadrature the clothoid uses
std::pair<double, double> fresnel(double turn) {
  const int n = 200000;
  double c = 0, s = 0;
  for (int i = 0; i <= n; ++i) {
    const double t = double(i) / n, w = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
    c += w * std::cos(turn * t * t / 2), s += w * std::sin(turn * t * t / 2);
  }
  return {c / (3.0 * n), s / (3.0 * n)};
}

// the largest jump of the curvature vector across the joints of a path's pieces
double curvature_jump(const std::vector<PathSegment>& pieces) {
  double worst = 0;
  for (std::size_t i = 0; i + 1 < pieces.size(); ++i)
    worst = std::max(worst, (pieces[i].curvature(1) - pieces[i + 1].curvature(0)).norm());
  return worst;
}

TEST(Blend, AClothoidPairLeavesTheCornerByTheToleranceWithContinuousCurvature) {
  for (const double turn : {kPi / 2, kPi / 6, 2.5}) {
    SCOPED_TRACE(turn);
    const std::vector<Vec3> points{{0, 0, 0}, {1, 0, 0}, {1 + std::cos(turn), std::sin(turn), 0}};
    std::vector<CornerBlend> report;
    const double tol = 0.01;
    const auto pieces = blend_corners(polyline_pieces(points), tol, &report, BlendShape::Clothoid);
    ASSERT_EQ(report.size(), 1u);
    ASSERT_EQ(pieces.size(), 4u);  // line, two clothoids, line
    const auto [C, S] = fresnel(turn);
    const double L = tol * std::cos(turn / 2) / S, d = L * (C + S * std::tan(turn / 2));
    EXPECT_NEAR(report[0].length_m, 2 * L, 1e-12);
    EXPECT_NEAR(report[0].radius_m, L / turn, 1e-12);
    EXPECT_NEAR(report[0].deviation_m, tol, 1e-12);
    // the second clothoid, computed on its own, ends where the outgoing line starts
    EXPECT_NEAR((spiral_segment(pieces[2].from, pieces[2].start_dir, pieces[2].normal,
                                pieces[2].kappa0, pieces[2].kappa_rate, pieces[2].spiral_length_m)
                     .to -
                 Vec3(1 + d * std::cos(turn), d * std::sin(turn), 0))
                    .norm(),
                0, 1e-12);
    EXPECT_NEAR((pieces[1].from - Vec3(1 - d, 0, 0)).norm(), 0, 1e-14);
    const Contour c = make_path(pieces);
    EXPECT_NEAR(c.distance(Vec3(1, 0, 0)), tol, 1e-12);  // the corner, off the path by tol
    EXPECT_LT(tangent_jump(pieces), 1e-12);
    EXPECT_LT(curvature_jump(pieces), 1e-9);  // 0 at both lines, 1/radius at the bisector
    EXPECT_NEAR(pieces[1].curvature(1).norm(), turn / L, 1e-9);
    EXPECT_LE(max_distance_from(c, make_polyline(points)), tol + 1e-12);
    // the same corner turned the other way round: the same pair, mirrored
    std::vector<CornerBlend> mirrored;
    const std::vector<Vec3> flipped{{0, 0, 0}, {1, 0, 0}, {1 + std::cos(turn), -std::sin(turn), 0}};
    const auto other =
        blend_corners(polyline_pieces(flipped), tol, &mirrored, BlendShape::Clothoid);
    EXPECT_NEAR(mirrored.at(0).length_m, report[0].length_m, 1e-15);
    EXPECT_NEAR(make_path(other).distance(Vec3(1, 0, 0)), tol, 1e-12);
    for (double f : {0.2, 0.5, 0.9}) {
      const Vec3 a = pieces[1].point(f), b = other[1].point(f);
      EXPECT_NEAR((a - Vec3(b.x(), -b.y(), b.z())).norm(), 0, 1e-14);
    }
  }
}

TEST(Blend, AClothoidsDistanceIsTheNearestOfItsPoints) {
  const PathSegment g =
      spiral_segment(Vec3(0.1, 0.2, 0.3), Vec3(1, 1, 0), Vec3(0, 0, 1), 0, 300, 0.01);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-0.01, 0.02);
  for (int i = 0; i < 50; ++i) {
    const Vec3 p = g.from + Vec3(u(rng), u(rng), u(rng) / 4);
    double best = INFINITY;
    for (int k = 0; k <= 20000; ++k) best = std::min(best, (g.point(k / 20000.0) - p).norm());
    // sampled every 0.5 µm: the sampled nearest point is at most 0.25 µm off, so its distance
    // is above the exact one by at most (0.25 µm)²/(2·distance) plus round-off
    EXPECT_LE(g.distance(p), best + 1e-12);
    EXPECT_GE(g.distance(p), best - 1e-8);
  }
}

TEST(Blend, AShortPieceShrinksTheClothoidsToItsMiddle) {
  const std::vector<Vec3> points{{0, 0, 0}, {0.01, 0, 0}, {0.01, 1, 0}};
  std::vector<CornerBlend> report;
  const auto pieces = blend_corners(polyline_pieces(points), 0.01, &report, BlendShape::Clothoid);
  ASSERT_EQ(report.size(), 1u);
  EXPECT_TRUE(report[0].shrunk);
  EXPECT_NEAR((pieces.front().to - Vec3(0.005, 0, 0)).norm(), 0, 1e-15);
  EXPECT_LT(report[0].deviation_m, 0.01);
  EXPECT_NEAR(make_path(pieces).distance(Vec3(0.01, 0, 0)), report[0].deviation_m, 1e-12);
}

TEST(Blend, AShortPieceShrinksTheBlendToItsMiddle) {
  const std::vector<Vec3> points{{0, 0, 0}, {0.01, 0, 0}, {0.01, 1, 0}};
  std::vector<CornerBlend> report;
  const auto pieces = blend_corners(polyline_pieces(points), 0.01, &report);
  ASSERT_EQ(report.size(), 1u);
  EXPECT_TRUE(report[0].shrunk);
  EXPECT_NEAR(report[0].radius_m, 0.005, 1e-15);  // d = half of 10 mm, r = d / tan 45°
  EXPECT_NEAR(report[0].deviation_m, 0.005 * (std::sqrt(2.0) - 1), 1e-15);
  EXPECT_NEAR(make_path(pieces).distance(Vec3(0.01, 0, 0)), report[0].deviation_m, 1e-14);
}

TEST(Blend, ColinearPointsAndAReversalAreHandledNotRefused) {
  std::vector<CornerBlend> report;
  const auto straight =
      blend_corners(polyline_pieces({{0, 0, 0}, {0.5, 0, 0}, {1, 0, 0}}), 0.01, &report);
  EXPECT_TRUE(report.empty());
  EXPECT_NEAR(make_path(straight).length_m(), 1, 1e-15);
  const auto back =
      blend_corners(polyline_pieces({{0, 0, 0}, {1, 0, 0}, {0.5, 0, 0}}), 0.01, &report);
  ASSERT_EQ(report.size(), 1u);
  EXPECT_STREQ(report[0].status, "reversal");
  EXPECT_EQ(report[0].deviation_m, 0);
  EXPECT_NEAR(make_path(back).length_m(), 1.5, 1e-15);
  EXPECT_THROW(blend_corners(polyline_pieces({{0, 0, 0}, {1, 0, 0}}), 0, nullptr), Error);
}

TEST(Blend, EveryCornerOfAPolylineInSpaceWithinTheTolerance) {
  // a zig-zag in 3D with corners of every sharpness, short and long pieces
  const std::vector<Vec3> points{{0.4, -0.1, 0.3},   {0.45, -0.1, 0.3},  {0.45, -0.05, 0.32},
                                 {0.5, -0.049, 0.3}, {0.502, 0.0, 0.3},  {0.4, 0.01, 0.35},
                                 {0.41, 0.1, 0.3},   {0.41, 0.103, 0.3}, {0.5, 0.1, 0.25}};
  const double tol = 0.002;
  std::vector<CornerBlend> report;
  const auto pieces = blend_corners(polyline_pieces(points), tol, &report);
  ASSERT_EQ(report.size(), points.size() - 2);
  const Contour c = make_path(pieces);
  for (const CornerBlend& b : report) {
    EXPECT_STREQ(b.status, "blended");
    EXPECT_LE(b.deviation_m, tol + 1e-15) << "corner " << b.corner;
    EXPECT_NEAR(c.distance(b.point_m), b.deviation_m, 1e-12) << "corner " << b.corner;
    if (!b.shrunk) {
      EXPECT_NEAR(b.deviation_m, tol, 1e-15) << "corner " << b.corner;
    }
  }
  EXPECT_LT(tangent_jump(pieces), 1e-9);
  EXPECT_LE(max_distance_from(c, make_polyline(points)), tol + 1e-12);
}

// every corner of `pieces` blended within tol, checked from the outside: each corner's distance
// from the blended path, the path's distance from the original one, tangents at every joint
void expect_blended_within(const std::vector<PathSegment>& pieces, double tol, int corners) {
  std::vector<CornerBlend> report;
  const auto blended = blend_corners(pieces, tol, &report);
  ASSERT_EQ(int(report.size()), corners);
  const Contour c = make_path(blended), original = make_path(pieces);
  for (const CornerBlend& b : report) {
    EXPECT_STREQ(b.status, "blended") << "corner " << b.corner;
    EXPECT_LE(b.deviation_m, tol * (1 + 1e-9)) << "corner " << b.corner;
    EXPECT_NEAR(c.distance(b.point_m), b.deviation_m, 1e-9) << "corner " << b.corner;
    if (!b.shrunk) {
      EXPECT_NEAR(b.deviation_m, tol, 1e-9 * tol) << "corner " << b.corner;
    }
  }
  EXPECT_LT(tangent_jump(blended), 1e-6);
  EXPECT_LE(max_distance_from(c, original), tol * (1 + 1e-6));
  EXPECT_LT(c.length_m(), original.length_m());
}

TEST(Blend, CornersAtArcsEitherWayRound) {
  // the built-in part: four corners where a line meets an arc, turning both ways
  const Scenario part = load_scenario("ur5-gcode-part");
  expect_blended_within(part.contour.segments_m, 0.001, 4);
  expect_blended_within(part.contour.segments_m, 0.004, 4);
  // two arcs meeting at an angle, and the mirrored pair (y flipped): the same blend
  const PathSegment a = arc_segment(Vec3(0, 0, 0), Vec3(0, 0.1, 0), Vec3::UnitZ(), kPi / 3);
  const PathSegment b = arc_segment(a.to, a.to + Vec3(0.05, 0, 0), Vec3::UnitZ(), -kPi / 2);
  expect_blended_within({a, b}, 0.002, 1);
  const auto flip = [](PathSegment p) {
    const auto f = [](const Vec3& v) { return Vec3(v.x(), -v.y(), v.z()); };
    p.from = f(p.from), p.to = f(p.to), p.center = f(p.center), p.sweep_rad = -p.sweep_rad;
    return p;
  };
  expect_blended_within({flip(a), flip(b)}, 0.002, 1);
  std::vector<CornerBlend> ra, rb;
  blend_corners({a, b}, 0.002, &ra);
  blend_corners({flip(a), flip(b)}, 0.002, &rb);
  EXPECT_NEAR(ra.at(0).radius_m, rb.at(0).radius_m, 1e-12);
  // an arc leaving a line: equal to the line pair's closed form as the arc's radius grows
  const PathSegment line = line_segment(Vec3(-1, 0, 0), Vec3(0, 0, 0));
  const PathSegment wide = arc_segment(Vec3(0, 0, 0), Vec3(-1e4, 1e4, 0), Vec3::UnitZ(), 1e-4);
  std::vector<CornerBlend> r;
  blend_corners({line, wide}, 0.001, &r);
  const double turn = r.at(0).turn_rad;
  EXPECT_NEAR(turn, kPi / 4, 1e-4);
  EXPECT_NEAR(r[0].radius_m, 0.001 / (1 / std::cos(turn / 2) - 1), 1e-6);
}

TEST(Blend, TheRectangleBlendedIsTrackedCloserAtItsCorners) {
  Scenario sharp = load_scenario("ur5-rectangle");
  Scenario round = sharp;
  round.contour.blend_tolerance_m = 0.002;
  const Contour blended = round.contour.build();
  EXPECT_EQ(blended.type(), ContourType::Path);
  EXPECT_LT(blended.length_m(), sharp.contour.build().length_m());
  TrackRequest r;
  r.controller = ControllerKind::Tdc;
  const TrackResult a = track(sharp, r), b = track(round, r);
  ASSERT_EQ(a.run.result.status, RolloutStatus::Completed);
  ASSERT_EQ(b.run.result.status, RolloutStatus::Completed);
  // against its own (blended) path, the rounded rectangle's worst error is smaller
  EXPECT_LT(b.run.result.metrics.ec_max_m, a.run.result.metrics.ec_max_m);
}

}  // namespace
}  // namespace urtrace

namespace urtrace {
namespace {

TEST(Blend, AFineCurveOfShortPiecesBlendsIntoOnePath) {
  // 1 000 chords of 0.25 mm on a 40 mm circle (as CAM writes a curve): every blend cut to the
  // pieces' middles, the nanometre left of each line dropped rather than refused by make_path
  std::vector<Vec3> points;
  for (int i = 0; i <= 1000; ++i)
    points.emplace_back(0.04 * std::cos(2 * kPi * i / 1000), 0.04 * std::sin(2 * kPi * i / 1000),
                        0);
  for (const BlendShape shape : {BlendShape::Arc, BlendShape::Clothoid}) {
    std::vector<CornerBlend> report;
    const Contour c = make_path(blend_corners(polyline_pieces(points), 1e-5, &report, shape));
    EXPECT_EQ(report.size(), 999u);
    EXPECT_LE(max_distance_from(c, make_polyline(points)), 1e-5);
    for (const CornerBlend& b : report) EXPECT_LE(c.distance(b.point_m), 1e-5 + 1e-12);
  }
}

}  // namespace
}  // namespace urtrace
