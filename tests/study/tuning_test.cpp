#include "urtrace/study/tuning.hpp"

#include <filesystem>

#include <gtest/gtest.h>

#include "urtrace/error.hpp"

namespace urtrace {
namespace {

struct Case {
  const char* scenario;
  const char* fitness;
};

class Tuning : public ::testing::TestWithParam<Case> {};

// a small budget (SHADE, 12 × 11 evaluations) already beats the hand-chosen gains; the full
// paper budget is reported in docs/tuning.md
TEST_P(Tuning, BeatsTheHandGainsWithASmallBudget) {
  const Scenario s = load_scenario(GetParam().scenario);
  GainTuningRequest r;
  r.tuning.settings.algorithm = "shade";
  r.tuning.settings.np = 12;
  r.tuning.settings.generations = 10;
  r.tuning.settings.seed = 1;
  r.fitness = parse_fitness(GetParam().fitness);
  r.controller = ControllerKind::Pdc;
  r.space.bounds = s.tune.bounds_for(r.controller);
  r.tuning.threads = 2;
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) /
      ("tuning_" + std::string(GetParam().scenario) + "_" + GetParam().fitness);
  std::filesystem::remove_all(dir);
  // the library tunes without a file: no checkpoint asked, nothing written
  const GainTuningResult out = tune_gains(s, r);
  EXPECT_FALSE(std::filesystem::exists(dir));
  const double hand = out.summary["tuning"]["hand_gains"]["fitness"].get<double>();
  EXPECT_LT(out.tuning.run.best_f, hand);
  // the summary's metrics are those of the best gains, rolled out again
  EXPECT_EQ(out.summary["metrics"][GetParam().fitness].get<double>(), out.tuning.run.best_f);
  write_tuning(dir, out, r.controller);
  for (const char* f : {"gains.toml", "history.csv", "log.csv", "summary.json"})
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  // gains.toml reads back as the tuned gains
  const Gains back = load_gains_file((dir / "gains.toml").string());
  EXPECT_EQ(back.kp, out.gains.kp);
  EXPECT_EQ(back.ki, out.gains.ki);
}

INSTANTIATE_TEST_SUITE_P(PaperContours, Tuning,
                         ::testing::Values(Case{"paper-linear", "iae"}, Case{"paper-linear", "ise"},
                                           Case{"paper-linear", "msdae"},
                                           Case{"paper-circular", "iae"},
                                           Case{"paper-circular", "ise"},
                                           Case{"paper-circular", "msdae"}),
                         [](const ::testing::TestParamInfo<Case>& i) {
                           return std::string(i.param.scenario[6] == 'l' ? "Linear" : "Circular") +
                                  "_" + i.param.fitness;
                         });

TEST(GainSpace, MapsTheDecisionVectorAndKeepsUntunedGains) {
  GainSpace space;
  space.params = {Gain::Kd, Gain::Kp};
  space.base.ki.setConstant(7);
  std::vector<double> x(12);
  for (int i = 0; i < 12; ++i) x[i] = i;
  const Gains g = space.gains_from(x.data());
  EXPECT_EQ(g.kd[0], 0);
  EXPECT_EQ(g.kd[5], 5);
  EXPECT_EQ(g.kp[0], 6);
  EXPECT_EQ(g.ki[3], 7);
  space.bounds.upper.kd[4] = 20;
  const tune::Bounds b = space.box();
  EXPECT_EQ(b.upper[4], 20);
  EXPECT_EQ(b.upper[6], 10000);
}

TEST(GainSpace, BadBoundsAndParamsAreNamed) {
  GainSpace space;
  space.bounds.lower.kd[2] = 50;
  space.bounds.upper.kd[2] = 20;
  try {
    space.validate();
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.field(), "bounds");
    EXPECT_NE(std::string(e.what()).find("bounds: the lower bound 50 of kd of joint 3 must lie "
                                         "below its upper bound 20"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW((void)parse_gain("kq"), Error);
  // a gain named twice was once accepted
  GainSpace twice;
  twice.params = {Gain::Kp, Gain::Kp};
  try {
    twice.validate();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("params: kp is named twice"), std::string::npos);
  }
}

TEST(GainTuningProblem, FitnessIsTheRolloutsAndPureAcrossWorkers) {
  const Scenario s = load_scenario("paper-linear");
  const TrackingModel p = prepare_track(s, ControllerKind::Tdc);
  GainSpace space;
  space.bounds = s.tune.bounds_for(ControllerKind::Tdc);
  GainTuningProblem problem(s, p, Fitness::Ise, space);
  const auto w1 = problem.make_workspace(), w2 = problem.make_workspace();
  const Gains hand = scenario_gains(s, ControllerKind::Tdc);
  std::vector<double> x;
  for (const Joints* g : {&hand.kp, &hand.kd, &hand.ki})
    for (int j = 0; j < 6; ++j) x.push_back((*g)[j]);
  // a used workspace gives what a fresh one does: nothing carries over between evaluations
  const double a = problem.fitness(x.data(), *w1), b = problem.fitness(x.data(), *w2);
  EXPECT_EQ(a, b);
  EXPECT_EQ(problem.fitness(x.data(), *w1), a);
  EXPECT_EQ(a, run_track(p, s, hand, false).result.metrics.ise);
}

}  // namespace
}  // namespace urtrace
