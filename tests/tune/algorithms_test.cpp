#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>

#include <gtest/gtest.h>
#include <pagmo/algorithms/cmaes.hpp>
#include <pagmo/algorithms/pso.hpp>
#include <pagmo/algorithms/sade.hpp>
#include <pagmo/algorithms/sga.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>

#include "urtrace/error.hpp"
#include "urtrace/tune/algorithm.hpp"
#include "urtrace/tune/run.hpp"

namespace urtrace::tune {
namespace {

RunResult solve(Problem& p, AlgorithmSettings s, int threads = 1, RunOptions o = {}) {
  auto a = make_algorithm(s);
  ThreadPoolEvaluator e(threads);
  return run_optimisation(p, *a, e, s, o);
}

AlgorithmSettings settings(const std::string& name, int np, int generations,
                           std::uint64_t seed = 7) {
  AlgorithmSettings s;
  s.algorithm = name;
  s.np = np;
  s.generations = generations;
  s.seed = seed;
  return s;
}

bool same_history(const RunResult& a, const RunResult& b) {
  if (a.history.size() != b.history.size()) return false;
  for (std::size_t i = 0; i < a.history.size(); ++i) {
    const auto &x = a.history[i], &y = b.history[i];
    // bit-identical numbers; only the wall time may differ
    if (x.generation != y.generation || x.evaluations != y.evaluations || x.best != y.best ||
        x.mean != y.mean || x.std != y.std)
      return false;
  }
  return a.best_x == b.best_x && a.best_f == b.best_f;
}

struct Optimum {
  const char* algorithm;
  const char* function;
  int dimension, generations;
  double tolerance;  // on the worst over seeds 1-5 of f(best) − f(optimum) = f(best)
};

class ReachesKnownOptima : public ::testing::TestWithParam<Optimum> {};

TEST_P(ReachesKnownOptima, WithinTheStatedBudget) {
  const Optimum& c = GetParam();
  const double range = std::string(c.function) == "rastrigin" ? 5.12 : 5.0;
  TestFunction f(c.function, std::size_t(c.dimension), -range, range);
  double worst = 0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const RunResult r = solve(f, settings(c.algorithm, 30, c.generations, seed));
    worst = std::max(worst, r.best_f);
    EXPECT_EQ(r.evaluations, 30L * (c.generations + 1)) << c.algorithm;
  }
  EXPECT_LT(worst, c.tolerance) << c.algorithm << " on " << c.function;
}

// NP 30 throughout; sphere and Rosenbrock in 4-D on [-5, 5], Rastrigin in 2-D on [-5.12, 5.12].
// Where a tolerance is loose it is the algorithm's known behaviour at the paper's F = 0.5,
// CR = 0.9, not a defect: DE/rand/1/bin stagnates in Rosenbrock's valley (pagmo's de with the
// same settings does too), DE/best/1/bin and CMA-ES stop in local minima (Rosenbrock's at 3.7,
// Rastrigin's at 0.995), and the GA converges slowly (reference [8] of the paper saw the same).
INSTANTIATE_TEST_SUITE_P(
    StandardFunctions, ReachesKnownOptima,
    ::testing::Values(
        Optimum{"de", "sphere", 4, 100, 1e-8}, Optimum{"de", "rosenbrock", 4, 300, 1.0},
        Optimum{"de", "rastrigin", 2, 100, 1e-9}, Optimum{"de-best", "sphere", 4, 100, 1e-20},
        Optimum{"de-best", "rosenbrock", 4, 300, 4.0}, Optimum{"de-best", "rastrigin", 2, 100, 1.0},
        Optimum{"shade", "sphere", 4, 100, 1e-9}, Optimum{"shade", "rosenbrock", 4, 300, 1e-10},
        Optimum{"shade", "rastrigin", 2, 300, 1e-9}, Optimum{"lshade", "sphere", 4, 100, 1e-12},
        Optimum{"lshade", "rosenbrock", 4, 300, 1e-10},
        Optimum{"lshade", "rastrigin", 2, 100, 1e-9}, Optimum{"pagmo-sade", "sphere", 4, 100, 1e-8},
        Optimum{"pagmo-sade", "rosenbrock", 4, 300, 1e-3},
        Optimum{"pagmo-sade", "rastrigin", 2, 100, 1e-9},
        Optimum{"pagmo-pso", "sphere", 4, 300, 1e-12},
        Optimum{"pagmo-pso", "rosenbrock", 4, 1000, 0.1},
        Optimum{"pagmo-pso", "rastrigin", 2, 300, 1e-9},
        Optimum{"pagmo-sga", "sphere", 4, 1000, 1e-3},
        Optimum{"pagmo-sga", "rastrigin", 2, 1000, 0.2},
        Optimum{"pagmo-cmaes", "sphere", 4, 100, 1e-15},
        Optimum{"pagmo-cmaes", "rosenbrock", 4, 300, 1e-20},
        Optimum{"pagmo-cmaes", "rastrigin", 2, 100, 1.0}),
    [](const ::testing::TestParamInfo<Optimum>& i) {
      std::string n = std::string(i.param.algorithm) + "_" + i.param.function;
      for (auto& ch : n)
        if (ch == '-') ch = '_';
      return n;
    });

class EveryAlgorithm : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryAlgorithm, OneSeedGivesOneHistoryForAnyThreadCount) {
  TestFunction f("rosenbrock", 4, -5, 5);
  const auto s = settings(GetParam(), 12, 15, 99);
  const RunResult a = solve(f, s, 1), b = solve(f, s, 1), c = solve(f, s, 2);
  EXPECT_TRUE(same_history(a, b));
  EXPECT_TRUE(same_history(a, c)) << "T=1 and T=2 differ";
  const RunResult other = solve(f, settings(GetParam(), 12, 15, 100), 1);
  EXPECT_FALSE(same_history(a, other)) << "another seed should give another run";
}

TEST_P(EveryAlgorithm, ResumedRunEqualsTheUninterruptedOne) {
  // (pagmo 2.18 cannot save pso's velocities: a resumed pso run starts again from its seed)
  TestFunction f("rastrigin", 3, -5.12, 5.12);
  const auto s = settings(GetParam(), 12, 12, 5);
  const RunResult whole = solve(f, s, 2);

  const std::string cp = ::testing::TempDir() + "/resume_" + GetParam() + ".json";
  std::filesystem::remove(cp);
  std::atomic<bool> stop{false};
  RunOptions o;
  o.checkpoint = cp;
  o.stop = &stop;
  const bool pso = GetParam() == std::string("pagmo-pso");
  if (pso) {
    // pso does all its work in its first generation: a stop after it keeps the whole result
    o.on_generation = [&stop](const GenerationRecord& r) {
      if (r.generation == 5) stop = true;
    };
    const RunResult kept = solve(f, s, 2, o);
    EXPECT_FALSE(kept.interrupted);
    EXPECT_TRUE(same_history(whole, kept));
    std::filesystem::remove(cp);
    stop = false;
  }
  // as SIGINT would, mid-run (pso: before its one call). L-SHADE's population shrinks, so its
  // budget lasts more generations than `generations`: it stops past them (the checkpoint's
  // checker once refused every history longer than generations + 1)
  const bool lshade = GetParam() == std::string("lshade");
  const int stop_at = pso ? 0 : lshade ? s.generations + 2 : 5;
  if (lshade) {
    ASSERT_GT(whole.history.back().generation, stop_at);
  }
  o.on_generation = [&stop, stop_at](const GenerationRecord& r) {
    if (r.generation == stop_at) stop = true;
  };
  const RunResult first = solve(f, s, 2, o);
  ASSERT_TRUE(first.interrupted);
  ASSERT_EQ(first.history.back().generation, stop_at);

  RunOptions again;
  again.checkpoint = cp;
  again.resume = true;
  const RunResult resumed = solve(f, s, 1, again);
  EXPECT_FALSE(resumed.interrupted);
  EXPECT_TRUE(same_history(whole, resumed));
}

TEST_P(EveryAlgorithm, NanAndInfinityScoreWorstAndTheRunGoesOn) {
  struct Holey final : Problem {
    std::size_t dimension() const override { return 3; }
    Bounds bounds() const override { return {{-5, -5, -5}, {5, 5, 5}}; }
    double fitness(const double* x, Workspace&) const override {
      if (x[0] > 2) return NAN;       // a rollout that produced NaN
      if (x[1] > 3) return INFINITY;  // or overflowed
      return x[0] * x[0] + x[1] * x[1] + x[2] * x[2];
    }
  } p;
  const RunResult r = solve(p, settings(GetParam(), 12, 30), 2);
  EXPECT_LT(r.best_f, 1.0);
  for (const auto& h : r.history) EXPECT_TRUE(std::isfinite(h.mean));
}

// the history up to and including generation g of `whole`, number for number
void expect_prefix(const RunResult& whole, const RunResult& part, int g) {
  ASSERT_EQ(part.history.size(), std::size_t(g + 1));
  for (int k = 0; k <= g; ++k) {
    EXPECT_EQ(part.history[k].best, whole.history[k].best) << "generation " << k;
    EXPECT_EQ(part.history[k].evaluations, whole.history[k].evaluations) << "generation " << k;
  }
  EXPECT_EQ(part.best_f, whole.history[g].best);
}

TEST_P(EveryAlgorithm, EachStoppingCriterionStopsWhereItShouldAndResumesIntoTheWholeRun) {
  TestFunction f("rastrigin", 3, -5.12, 5.12);
  const auto s = settings(GetParam(), 12, 20, 3);
  if (!make_algorithm(s)->stoppable()) GTEST_SKIP() << GetParam() << " runs in one call";
  const RunResult whole = solve(f, s, 2);
  ASSERT_GT(whole.history.size(), 12u);
  const std::string cp = ::testing::TempDir() + "/stop_" + GetParam() + ".json";
  auto resumed_whole = [&] {
    RunOptions r;
    r.checkpoint = cp;
    r.resume = true;
    const RunResult again = solve(f, s, 1, r);
    EXPECT_EQ(again.stop_reason, StopReason::Budget);
    EXPECT_TRUE(same_history(whole, again)) << "a stopped run resumes into the whole run";
  };

  // target: the whole run's best at generation 8; the stop is at the first generation at or below
  const double target = whole.history[8].best;
  int at = 0;
  while (whole.history[std::size_t(at)].best > target) ++at;
  std::filesystem::remove(cp);
  RunOptions o;
  o.checkpoint = cp;
  o.criteria.target_fitness = target;
  const RunResult t = solve(f, s, 2, o);
  EXPECT_EQ(t.stop_reason, StopReason::Target);
  expect_prefix(whole, t, at);
  resumed_whole();

  // stall: the first generation g >= 3 whose best improved by less than 20 % on generation g-3
  const int window = 3;
  const double tolerance = 0.2;
  int stall = -1;
  for (int g = window; g < int(whole.history.size()) && stall < 0; ++g) {
    const double then = whole.history[std::size_t(g - window)].best,
                 now = whole.history[std::size_t(g)].best;
    if ((then - now) / std::max(std::abs(then), 1e-300) < tolerance) stall = g;
  }
  ASSERT_GE(stall, window) << "the case should stall somewhere";
  std::filesystem::remove(cp);
  o.criteria = {};
  o.criteria.stall_generations = window;
  o.criteria.stall_tolerance = tolerance;
  const RunResult st = solve(f, s, 2, o);
  EXPECT_EQ(st.stop_reason, StopReason::Stall);
  expect_prefix(whole, st, stall);
  resumed_whole();

  // time: a limit passed as soon as the initial population is evaluated
  std::filesystem::remove(cp);
  o.criteria = {};
  o.criteria.max_seconds = 1e-9;
  const RunResult ti = solve(f, s, 2, o);
  EXPECT_EQ(ti.stop_reason, StopReason::Time);
  expect_prefix(whole, ti, 0);
  resumed_whole();
}

// every generation's row holds the evaluations made by its end and when it ended, also where
// the algorithm runs them all in one call and replays them (pagmo-pso, whose rows all said the
// whole budget at the end's time before): the counts grow by one population per generation
// (L-SHADE's shrinks), and each evaluation takes 0.2 ms, so the times grow too
TEST_P(EveryAlgorithm, EachGenerationIsRecordedWithItsOwnEvaluationsAndTime) {
  struct Slow final : Problem {
    std::size_t dimension() const override { return 3; }
    Bounds bounds() const override { return {Vector(3, -5), Vector(3, 5)}; }
    double fitness(const double* x, Workspace&) const override {
      std::this_thread::sleep_for(std::chrono::microseconds(200));
      return x[0] * x[0] + x[1] * x[1] + x[2] * x[2];
    }
  } p;
  const int np = 8, generations = 5;
  const RunResult r = solve(p, settings(GetParam(), np, generations, 5), 1);
  // L-SHADE spends the same budget over more generations of a shrinking population
  if (GetParam() != "lshade") {
    ASSERT_EQ(r.history.size(), std::size_t(generations + 1));
  }
  EXPECT_EQ(r.history[0].evaluations, np);
  for (std::size_t g = 1; g < r.history.size(); ++g) {
    if (GetParam() == "lshade")
      EXPECT_GT(r.history[g].evaluations, r.history[g - 1].evaluations) << g;
    else
      EXPECT_EQ(r.history[g].evaluations, long(np) * long(g + 1)) << g;
    EXPECT_GT(r.history[g].elapsed_s, r.history[g - 1].elapsed_s) << g;
  }
  EXPECT_EQ(r.history.back().evaluations, r.evaluations);
}

TEST_P(EveryAlgorithm, InitialGuessesJoinTheInitialPopulationWithinItsBudget) {
  // the sphere's optimum as the user's guess: generation 0 already holds it
  struct Guessed final : Problem {
    std::size_t dimension() const override { return 4; }
    Bounds bounds() const override { return {Vector(4, -5), Vector(4, 5)}; }
    double fitness(const double* x, Workspace&) const override {
      return x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3];
    }
    std::vector<Vector> initial_guesses() const override { return {Vector(4, 0.0)}; }
  } p;
  const auto s = settings(GetParam(), 12, 3, 11);
  const RunResult r = solve(p, s, 2);
  EXPECT_EQ(r.history[0].best, 0.0);
  EXPECT_EQ(r.history[0].evaluations, 12);
  EXPECT_EQ(r.best_f, 0.0);
  EXPECT_EQ(r.best_x, Vector(4, 0.0));
  TestFunction plain("sphere", 4, -5, 5);
  EXPECT_GT(solve(plain, s, 2).history[0].best, 0.0) << "without the guess, generation 0 differs";
}

TEST(StopCriteria, BadCriteriaNameTheSettingAndValue) {
  StopCriteria c;
  c.target_fitness = NAN;
  EXPECT_THROW(c.validate(), Error);
  c = {};
  c.max_seconds = -1;
  try {
    c.validate();
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.field(), "max_seconds");
    EXPECT_NE(std::string(e.what()).find("got -1"), std::string::npos) << e.what();
  }
  c = {};
  c.stall_generations = -2;
  EXPECT_THROW(c.validate(), Error);
  c = {};
  c.stall_tolerance = 1.5;
  EXPECT_THROW(c.validate(), Error);
}

INSTANTIATE_TEST_SUITE_P(All, EveryAlgorithm, ::testing::ValuesIn(algorithm_names()),
                         [](const ::testing::TestParamInfo<std::string>& i) {
                           std::string n = i.param;
                           for (auto& ch : n)
                             if (ch == '-') ch = '_';
                           return n;
                         });

TEST(ResumeChecks, ACheckpointOfAnotherRunIsRefused) {
  TestFunction f("sphere", 3, -5, 5);
  const std::string cp = ::testing::TempDir() + "/resume_other.json";
  RunOptions o;
  o.checkpoint = cp;
  (void)solve(f, settings("de", 10, 3), 1, o);
  RunOptions again = o;
  again.resume = true;
  try {
    (void)solve(f, settings("de", 12, 3), 1, again);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("was written for another run: 'np' was 10, now 12"),
              std::string::npos)
        << e.what();
  }
}

struct BadSetting {
  const char* name;
  AlgorithmSettings settings;
  const char* message;
};

TEST(AlgorithmSettings, BadSettingsNameTheSettingAndValue) {
  auto with = [](auto change) {
    AlgorithmSettings s;
    change(s);
    return s;
  };
  const BadSetting cases[] = {
      {"np", with([](auto& s) { s.np = 3; }), "np: de needs a population of at least 4, got 3"},
      {"np-sade", with([](auto& s) { s.algorithm = "pagmo-sade", s.np = 6; }),
       "np: pagmo-sade needs a population of at least 7, got 6"},
      {"cr", with([](auto& s) { s.cr = 1.5; }), "cr must lie in [0, 1], got 1.5"},
      {"f0", with([](auto& s) { s.f = 0; }), "f must lie in (0, 2], got 0"},
      {"f", with([](auto& s) { s.f = 2.5; }), "f must lie in (0, 2], got 2.5"},
      {"gen", with([](auto& s) { s.generations = 0; }), "generations must be at least 1, got 0"},
      {"algo", with([](auto& s) { s.algorithm = "ga"; }),
       "unknown algorithm 'ga' (known: de, de-best, shade, lshade, pagmo-sade"},
  };
  for (const auto& c : cases) {
    try {
      c.settings.validate();
      ADD_FAILURE() << c.name << ": no error";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::BadInput);
      EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << e.what();
    }
  }
}

// a pagmo UDP of the same function, to call pagmo directly
struct DirectRastrigin {
  pagmo::vector_double fitness(const pagmo::vector_double& x) const {
    TestFunction f("rastrigin", x.size(), -5.12, 5.12);
    Workspace none;
    return {f.fitness(x.data(), none)};
  }
  std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const {
    return {pagmo::vector_double(3, -5.12), pagmo::vector_double(3, 5.12)};
  }
};

TEST(PagmoAdapter, GivesWhatCallingPagmoDirectlyGives) {
  const unsigned seed = 21, np = 14, gen = 20;
  for (const std::string name : {"pagmo-sade", "pagmo-pso", "pagmo-sga", "pagmo-cmaes"}) {
    pagmo::algorithm direct;
    if (name == "pagmo-sade")
      direct = pagmo::algorithm{pagmo::sade(gen, 7u, 1u, 0.0, 0.0, true, seed)};
    if (name == "pagmo-pso")
      direct = pagmo::algorithm{pagmo::pso(gen, 0.7298, 2.05, 2.05, 0.5, 5u, 2u, 4u, false, seed)};
    if (name == "pagmo-sga")
      direct = pagmo::algorithm{
          pagmo::sga(gen, .90, 1., 0.02, 1., 2u, "exponential", "polynomial", "tournament", seed)};
    if (name == "pagmo-cmaes")
      direct = pagmo::algorithm{pagmo::cmaes(gen, -1, -1, -1, -1, 0.5, 0.0, 0.0, true, true, seed)};
    pagmo::population pop(pagmo::problem{DirectRastrigin{}}, np, seed);
    pop = direct.evolve(pop);

    TestFunction f("rastrigin", 3, -5.12, 5.12);
    const RunResult ours = solve(f, settings(name, int(np), int(gen), seed), 2);
    EXPECT_EQ(ours.best_f, pop.champion_f()[0]) << name;
    EXPECT_EQ(ours.best_x, pop.champion_x()) << name;
    EXPECT_EQ(ours.evaluations, long(np) * (gen + 1)) << name;
  }
}

// a fitness made of parts: (x0 − k)² for parts k = 0 … 4, folded by their largest
class PartsProblem final : public Problem {
 public:
  std::size_t dimension() const override { return 1; }
  Bounds bounds() const override { return {{-10}, {10}}; }
  double fitness(const double* x, Workspace& w) const override {
    double v[5];
    for (int k = 0; k < 5; ++k) v[k] = part_fitness(x, k, w);
    return aggregate(v);
  }
  int parts() const override { return 5; }
  double part_fitness(const double* x, int k, Workspace&) const override {
    parts_done++;
    return (x[0] - k) * (x[0] - k);
  }
  double aggregate(const double* v) const override { return *std::max_element(v, v + 5); }
  mutable std::atomic<int> parts_done{0};
};

TEST(ThreadPoolEvaluator, SpreadsAFitnessMadeOfPartsOverItsWorkersAndFoldsThem) {
  // worst of (x − k)² over k = 0 … 4 is max(x², (x − 4)²): computed here in closed form
  for (int threads : {1, 3}) {
    PartsProblem p;
    ThreadPoolEvaluator e(threads);
    std::vector<Vector> xs;
    for (int i = 0; i < 7; ++i) xs.push_back({-3.0 + 1.5 * i});
    std::vector<double> f;
    e.evaluate(p, xs, f);
    ASSERT_EQ(f.size(), xs.size());
    for (std::size_t i = 0; i < xs.size(); ++i) {
      const double x = xs[i][0];
      EXPECT_EQ(f[i], std::max(x * x, (x - 4) * (x - 4))) << threads << " threads, x = " << x;
    }
    EXPECT_EQ(p.parts_done.load(), 35);  // every part once, none through fitness() as well
    EXPECT_EQ(e.evaluations(), 7);       // candidates, not parts
  }
}

}  // namespace
}  // namespace urtrace::tune
