// The G-code and waypoint readers against geometry worked out by hand: arc centres from I/J/K and
// from R of either sign, full circles, the three planes, units, incremental moves, modal motion,
// the words it ignores and those it refuses with file:line:column.

#include "urtrace/path/gcode.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include <gtest/gtest.h>

#include "../support.hpp"
#include "urtrace/error.hpp"
#include "urtrace/scenario/scenario.hpp"
#include "urtrace/scenario/track.hpp"

namespace urtrace {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kMm = 1e-3;

GcodeProgram read(const std::string& text) {
  return parse_gcode(text, "part.nc");
}

// the message of what parse_gcode refuses
std::string refusal(const std::string& text) {
  try {
    read(text);
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::BadInput);
    return e.what();
  }
  ADD_FAILURE() << "accepted: " << text;
  return "";
}

void expect_near(const Vec3& a, const Vec3& b, double tol = 1e-12) {
  EXPECT_NEAR((a - b).norm(), 0, tol) << a.transpose() << " vs " << b.transpose();
}

TEST(Gcode, QuarterArcFromIJCounterClockwise) {
  const GcodeProgram g = read("G21 G90 G17\nG0 X10 Y0\nG3 X0 Y10 I-10 J0 F600\n");
  ASSERT_EQ(g.moves.size(), 1u);
  const PathSegment& a = g.moves[0].segment;
  EXPECT_TRUE(a.arc);
  expect_near(a.center, Vec3::Zero());
  EXPECT_NEAR(a.radius_m, 10 * kMm, 1e-15);
  EXPECT_NEAR(a.sweep_rad, kPi / 2, 1e-12);
  EXPECT_NEAR(a.length_m(), kPi / 2 * 10 * kMm, 1e-15);
  expect_near(a.point(0.5), 10 * kMm * Vec3(std::cos(kPi / 4), std::sin(kPi / 4), 0));
  expect_near(a.point(1), Vec3(0, 10 * kMm, 0));
  expect_near(a.tangent(0), Vec3(0, 1, 0));
  EXPECT_NEAR(g.moves[0].feed_m_s, 600 * kMm / 60, 1e-15);  // 600 mm/min
  EXPECT_EQ(g.arcs, 1);
  // distance: outside the circle at 0 deg, and beyond the sweep (the nearer end)
  EXPECT_NEAR(a.distance(Vec3(20 * kMm, 0, 0)), 10 * kMm, 1e-15);
  EXPECT_NEAR(a.distance(Vec3(0, -20 * kMm, 0)), std::hypot(10, 20) * kMm, 1e-15);
  EXPECT_NEAR(a.distance(Vec3(0, 0, 5 * kMm)), std::hypot(10, 5) * kMm, 1e-15);
}

TEST(Gcode, TheSameEndsClockwiseGoTheLongWay) {
  const PathSegment a = read("G0 X10 Y0\nG2 X0 Y10 I-10 J0 F600").moves.at(0).segment;
  EXPECT_NEAR(a.sweep_rad, -3 * kPi / 2, 1e-12);
  EXPECT_NEAR(a.length_m(), 3 * kPi / 2 * 10 * kMm, 1e-15);
  expect_near(a.point(1.0 / 3), Vec3(0, -10 * kMm, 0), 1e-15);  // a quarter turn clockwise
  // the sweep's far side is on the arc, the short way's middle is not
  EXPECT_NEAR(a.distance(Vec3(-20 * kMm, 0, 0)), 10 * kMm, 1e-15);
  EXPECT_GT(a.distance(Vec3(10 * kMm * std::cos(kPi / 4), 10 * kMm * std::sin(kPi / 4), 0)),
            7 * kMm);
}

TEST(Gcode, RadiusOfEitherSignPicksTheCentre) {
  // from (10, 0) to (0, 10): the chord's bisector holds (0, 0) and (10, 10)
  struct Case {
    const char* code;
    Vec3 center;
    double sweep;
  };
  for (const Case& c : {Case{"G2 X0 Y10 R10", Vec3(10, 10, 0), -kPi / 2},
                        Case{"G2 X0 Y10 R-10", Vec3(0, 0, 0), -3 * kPi / 2},
                        Case{"G3 X0 Y10 R10", Vec3(0, 0, 0), kPi / 2},
                        Case{"G3 X0 Y10 R-10", Vec3(10, 10, 0), 3 * kPi / 2}}) {
    const PathSegment a = read(std::string("G0 X10 Y0\n") + c.code + " F100").moves.at(0).segment;
    expect_near(a.center, c.center * kMm, 1e-15);
    EXPECT_NEAR(a.sweep_rad, c.sweep, 1e-12) << c.code;
    expect_near(a.to, Vec3(0, 10 * kMm, 0));
    expect_near(a.point(1 - 1e-12), Vec3(0, 10 * kMm, 0), 1e-12);
  }
}

TEST(Gcode, FullCircleFromIJ) {
  const GcodeProgram g = read("G0 X10 Y0\nG3 X10 Y0 I-10 J0 F600");
  const PathSegment& a = g.moves.at(0).segment;
  EXPECT_NEAR(a.sweep_rad, 2 * kPi, 1e-12);
  EXPECT_NEAR(a.length_m(), 2 * kPi * 10 * kMm, 1e-15);
  expect_near(a.point(0.5), Vec3(-10 * kMm, 0, 0), 1e-15);
  const Contour c = make_path({a});
  EXPECT_NEAR(c.distance(Vec3(0, 0, 0)), 10 * kMm, 1e-15);
  EXPECT_NEAR(c.distance(Vec3(0, -13 * kMm, 0)), 3 * kMm, 1e-15);
  EXPECT_NE(
      refusal("G0 X10 Y0\nG2 X10 Y0 R5 F100").find("part.nc:2:1: R cannot give a full circle"),
      std::string::npos);
}

TEST(Gcode, PlanesTurnAboutTheirNormals) {
  // G18 is the ZX plane, normal +Y: counter-clockwise about +Y turns Z towards X, so from X to
  // Z the quarter is clockwise (G2)
  const PathSegment zx = read("G18 G0 X10 Z0\nG2 X0 Z10 I-10 K0 F600").moves.at(0).segment;
  expect_near(zx.normal, Vec3::UnitY());
  EXPECT_NEAR(zx.sweep_rad, -kPi / 2, 1e-12);
  expect_near(zx.point(0.5), 10 * kMm * Vec3(std::cos(kPi / 4), 0, std::sin(kPi / 4)), 1e-15);
  const PathSegment zx3 = read("G18 G0 X10 Z0\nG3 X0 Z10 I-10 K0 F600").moves.at(0).segment;
  EXPECT_NEAR(zx3.sweep_rad, 3 * kPi / 2, 1e-12);
  // G19 is YZ, normal +X: from Y to Z counter-clockwise is the quarter
  const PathSegment yz = read("G19 G0 Y10 Z0\nG3 Y0 Z10 J-10 K0 F600").moves.at(0).segment;
  expect_near(yz.normal, Vec3::UnitX());
  EXPECT_NEAR(yz.sweep_rad, kPi / 2, 1e-12);
  expect_near(yz.point(0.5), 10 * kMm * Vec3(0, std::cos(kPi / 4), std::sin(kPi / 4)), 1e-15);
  // a word of another plane's centre is refused
  EXPECT_NE(refusal("G0 X10 Y0\nG3 X0 Y10 K-10 F100").find("K has no meaning for an arc in the XY"),
            std::string::npos);
  EXPECT_NE(refusal("G0 X10 Y0\nG3 X0 Y10 Z5 I-10 F100").find("part.nc:2:1: a helical arc"),
            std::string::npos);
}

TEST(Gcode, UnitsIncrementalAndModalMoves) {
  const GcodeProgram inch = read("G20 G0 X0 Y0\nG1 X1 F10");
  expect_near(inch.moves.at(0).segment.to, Vec3(0.0254, 0, 0));
  EXPECT_NEAR(inch.moves[0].feed_m_s, 10 * 0.0254 / 60, 1e-15);
  // the rapid before the first feed move positions the tool; later rapids are pieces
  const GcodeProgram inc = read("G91 G0 X1 Y1\nG1 X2 F100\nY3\nG0 X-1\ng1 x+.5");
  ASSERT_EQ(inc.moves.size(), 4u);
  expect_near(inc.moves[0].segment.from, Vec3(1, 1, 0) * kMm);
  expect_near(inc.moves[0].segment.to, Vec3(3, 1, 0) * kMm);
  expect_near(inc.moves[1].segment.to, Vec3(3, 4, 0) * kMm);  // modal G1
  EXPECT_TRUE(inc.moves[2].rapid);
  expect_near(inc.moves[2].segment.to, Vec3(2, 4, 0) * kMm);
  expect_near(inc.moves[3].segment.to, Vec3(2.5, 4, 0) * kMm);  // lower case, "+.5"
  EXPECT_EQ(inc.rapids, 1);
  EXPECT_EQ(inc.lines, 3);
  // absolute centres after G90.1
  const PathSegment abs = read("G90.1 G0 X20 Y10\nG3 X10 Y20 I10 J10 F100").moves.at(0).segment;
  expect_near(abs.center, Vec3(10, 10, 0) * kMm, 1e-15);
}

TEST(Gcode, CommentsNumbersAndWordsThatDoNotMove) {
  const GcodeProgram g = read(
      "%\nO0100 (a program)\nN10 G21 (metric) G90 ; absolute\nN20 M3 S1000\nT2 M6\nG54\n"
      "G0 X0 Y0\nG1 X5 F100 (cut)\nM30\nG1 X100\n%\n");
  ASSERT_EQ(g.moves.size(), 1u);  // nothing after M30
  expect_near(g.moves[0].segment.to, Vec3(5, 0, 0) * kMm);
  std::string notes;
  for (const std::string& n : g.notes) notes += n + "\n";
  EXPECT_NE(notes.find("M codes (spindle, coolant, tool change, stops: they do not move): ignored, "
                       "first at part.nc:4:5 (2 times)"),
            std::string::npos)
      << notes;
  EXPECT_NE(notes.find("S words"), std::string::npos) << notes;
  EXPECT_NE(notes.find("T words"), std::string::npos) << notes;
  EXPECT_NE(notes.find("G54-G59 (work offsets"), std::string::npos) << notes;
  EXPECT_NE(notes.find("M2/M30 (program end: what follows is not read): ignored, first at "
                       "part.nc:9:1"),
            std::string::npos)
      << notes;
}

TEST(Gcode, RefusesWhatMovesOtherwiseWithItsPlace) {
  const std::vector<std::pair<std::string, std::string>> cases{
      {"G0 X0\nG41 G1 X1 F100", "part.nc:2:1: G41 (cutter radius compensation)"},
      {"G1 X1 F100\nG5 X2", "part.nc:2:1: G5 (a spline) is not read"},
      {"G1 X1 F100\nG81 X2", "part.nc:2:1: G81 is not read (it may move the tool)"},
      {"G1 X1 Q5 F100", "part.nc:1:7: word Q5 is not a G-code word"},
      {"G1 X1 A10 F100", "part.nc:1:7: axis word A10 is not read"},
      {"G1 X1", "part.nc:1:1: a feed move (G1) before any feed rate F"},
      {"G1 X1 (oops", "part.nc:1:7: a comment '(' is never closed"},
      {"G1 X1..2 F100", "part.nc:1:4: 'X1..2' is not a number"},
      {"G1 X F100", "part.nc:1:4: the word 'X' has no number after it"},
      {"X1 Y2", "part.nc:1:1: a move with no motion mode in effect"},
      {"G0 X10 Y0\nG3 X0 Y11 I-10 J0 F100",
       "part.nc:2:1: the arc's end is not on its circle: radius 10 at the start, 11 at the end"},
      {"G0 X10 Y0\nG3 X0 Y10 F100", "an arc needs its centre"},
      {"G0 X0 Y0\nG2 X30 Y0 R10 F100", "radius R10 is shorter than half the chord (15)"},
      {"G1 X1 F-5", "part.nc:1:7: feed rate F-5 must be positive"},
      {"G93 G1 X1 F100", "G93 (inverse-time or per-revolution feed)"},
      {"G0 X1 Y1\nM30", "part.nc: no move that makes a path"},
      {"G1 X1 F100 $", "part.nc:1:12: unexpected character '$'"},
      {"G0 X10 Y0\nG1 F100\nG3\nI-10 K5", "part.nc:4:1: K has no meaning"}};
  for (const auto& [text, expected] : cases)
    EXPECT_NE(refusal(text).find(expected), std::string::npos)
        << text << "\n  got: " << refusal(text);
}

TEST(Waypoints, ColumnsByNameRepeatsDroppedErrorsByLine) {
  const Waypoints w = parse_waypoints(
      "z_m, x_m ,y_m,speed_m_s\n0.3,0.4,0,0.1\n0.3,0.4,0,0.2\n\n0.3,0.5,0.1,0.05\r\n", "path.csv");
  ASSERT_EQ(w.points_m.size(), 2u);
  expect_near(w.points_m[1], Vec3(0.5, 0.1, 0.3));
  EXPECT_EQ(w.speed_m_s, (std::vector<double>{0.1, 0.05}));
  ASSERT_EQ(w.notes.size(), 1u);
  EXPECT_EQ(w.notes[0], "path.csv:3: repeats the waypoint before it: dropped");
  const auto refused = [](const std::string& text) -> std::string {
    try {
      parse_waypoints(text, "path.csv");
    } catch (const Error& e) {
      return e.what();
    }
    return "accepted";
  };
  EXPECT_EQ(refused("x_m,y_m\n1,2\n"),
            "path.csv:1: the header must name x_m, y_m and z_m (metres in the file's frame)");
  EXPECT_EQ(refused("x_m,y_m,z_m,q\n"),
            "path.csv:1: column 'q' is none of x_m, y_m, z_m, speed_m_s (the header names the "
            "columns)");
  EXPECT_EQ(refused("x_m,y_m,z_m\n1,2,3\n1,2,x\n"), "path.csv:3: 'x' is not a number");
  EXPECT_EQ(refused("x_m,y_m,z_m\n1,2\n"), "path.csv:2: 2 cells, the header has 3");
  EXPECT_EQ(refused("x_m,y_m,z_m\n1,2,3\n1,2,3\n"),
            "path.csv: 1 distinct waypoints; a contour needs two at least");
}

TEST(GcodeScenario, TheBuiltInPartAndAFileBesideItsScenario) {
  const Scenario s = load_scenario("ur5-gcode-part");
  const Contour c = s.contour.build();
  EXPECT_EQ(c.type(), ContourType::Path);
  // 60 + 40 + 40 + 60 mm of lines, a quarter and a quarter and three quarters of r = 20 mm
  EXPECT_NEAR(c.length_m(), (200 + 50 * kPi) * kMm, 1e-12);
  expect_near(c.point_at(0), Vec3(0.40, -0.05, 0.30));
  expect_near(c.point_at(c.length_m()), Vec3(0.40, -0.05, 0.30));
  // the counter-clockwise quarter's middle: (60, 20) + 20 (cos -45, sin -45)
  expect_near(c.point_at((60 + 5 * kPi) * kMm),
              Vec3(0.40, -0.05, 0.30) +
                  kMm * Vec3(60 + 20 * std::cos(kPi / 4), 20 - 20 * std::sin(kPi / 4), 0),
              1e-12);
  // one note per kind: G40, G80, T, the M codes (M6, M3, M5), S and M30
  EXPECT_EQ(s.contour.notes.size(), 6u);

  // the same program in a file beside a scenario of its own, rotated a quarter turn
  const std::filesystem::path dir = testing::fresh_dir("gcode_scenario");
  std::filesystem::create_directories(dir);
  std::string program = builtin_scenario_text("ur5-gcode-part");
  program = program.substr(program.find("\n%\n") + 1);
  program = program.substr(0, program.find("\"\"\""));
  std::ofstream(dir / "part.nc") << program;
  std::ofstream(dir / "scene.toml")
      << "name = \"file part\"\n[contour]\ntype = \"gcode\"\nfile = \"part.nc\"\n"
         "origin_m = [0.4, 0.0, 0.3]\nrpy_rad = [0.0, 0.0, 1.5707963267948966]\nduration_s = 6\n"
         "[tool]\nrpy_rad = [3.141592653589793, 0.0, 0.0]\n";
  const Scenario f = load_scenario((dir / "scene.toml").string());
  const Contour fc = f.contour.build();
  EXPECT_NEAR(fc.length_m(), c.length_m(), 1e-12);
  expect_near(fc.point_at(60 * kMm), Vec3(0.4, 0.06, 0.3), 1e-12);  // X turned onto y
  EXPECT_EQ(f.contour.file_fnv1a64, s.contour.file_fnv1a64);        // the same text
  // a missing file, and a G-code error, name their file
  std::ofstream(dir / "missing.toml") << "[contour]\ntype = \"gcode\"\nfile = \"nope.nc\"\n"
                                         "duration_s = 6\n";
  try {
    load_scenario((dir / "missing.toml").string());
    FAIL() << "a missing file was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("nope.nc' is not a readable file"), std::string::npos)
        << e.what();
  }
  std::ofstream(dir / "bad.nc") << "G0 X0 Y0\nG42 G1 X5 F100\n";
  std::ofstream(dir / "bad.toml") << "[contour]\ntype = \"gcode\"\nfile = \"bad.nc\"\n"
                                     "duration_s = 6\n";
  try {
    load_scenario((dir / "bad.toml").string());
    FAIL() << "G42 was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "bad.nc").string() + ":2:1: G42"),
              std::string::npos)
        << e.what();
  }
}

TEST(GcodeScenario, AWaypointFileIsAPolylinePlacedByItsFrame) {
  const std::filesystem::path dir = testing::fresh_dir("waypoints_scenario");
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "path.csv") << "x_m,y_m,z_m\n0,0,0\n0.1,0,0\n0.1,0,0\n0.1,0.05,0\n";
  std::ofstream(dir / "scene.toml")
      << "[contour]\ntype = \"waypoints\"\nfile = \"path.csv\"\norigin_m = [0.4, -0.05, 0.3]\n"
         "duration_s = 3\n[tool]\nrpy_rad = [3.141592653589793, 0.0, 0.0]\n";
  const Scenario s = load_scenario((dir / "scene.toml").string());
  const Contour c = s.contour.build();
  EXPECT_EQ(c.type(), ContourType::Polyline);
  EXPECT_NEAR(c.length_m(), 0.15, 1e-15);
  expect_near(c.point_at(0.15), Vec3(0.5, 0.0, 0.3), 1e-15);
  ASSERT_EQ(s.contour.notes.size(), 1u);  // the repeated waypoint
  EXPECT_NE(s.contour.notes[0].find("path.csv:4: repeats the waypoint before it"),
            std::string::npos);
  // keys of another type are refused naming them
  std::ofstream(dir / "wrong.toml")
      << "[contour]\ntype = \"line\"\nfrom_m = [0.4, 0, 0.3]\n"
         "to_m = [0.5, 0, 0.3]\nfile = \"path.csv\"\nduration_s = 2\n";
  try {
    load_scenario((dir / "wrong.toml").string());
    FAIL() << "file on a line was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("[contour].file is for type \"gcode\" or \"waypoints\""),
              std::string::npos)
        << e.what();
  }
}

TEST(GcodeScenario, ThePartAndTheRectangleAreTracked) {
  for (const char* name : {"ur5-gcode-part", "ur5-rectangle"})
    for (ControllerKind kind : {ControllerKind::Tdc, ControllerKind::Pdc}) {
      TrackRequest r;
      r.controller = kind;
      const TrackResult out = track(load_scenario(name), r);
      EXPECT_EQ(out.run.result.status, RolloutStatus::Completed) << name << " " << to_string(kind);
      // the corners are passed at speed: errors there are the timing's, bounded here only
      // loosely (issue 22's blending and timing bring them down)
      EXPECT_LT(out.run.result.metrics.ec_max_m, 5e-3) << name << " " << to_string(kind);
      EXPECT_GT(out.run.result.metrics.ec_max_m, 0) << name;
    }
}

}  // namespace
}  // namespace urtrace
