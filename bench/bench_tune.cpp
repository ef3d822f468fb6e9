// Tuning benchmarks, each against a baseline in the same run:
//  - optimiser overhead per evaluation on a trivial function, urtrace's DE against pagmo2's de;
//  - throughput of the tuning problem with 1 and 2 threads against the bare rollout cost;
//  - where the two-thread efficiency goes (the machine's ceiling, the generation barrier).
// Every tuner at the paper's budget, with its time to good gains, is bench/time_to_target.cpp.

#include <algorithm>
#include <chrono>
#include <random>
#include <thread>
#include <vector>

#include <benchmark/benchmark.h>
#include <pagmo/algorithms/de.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>

#include "urtrace/scenario/tuning.hpp"
#include "urtrace/tune/run.hpp"

namespace {

using namespace urtrace;
using Clock = std::chrono::steady_clock;

struct PagmoSphere {
  pagmo::vector_double fitness(const pagmo::vector_double& x) const {
    double f = 0;
    for (double v : x) f += v * v;
    return {f};
  }
  std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const {
    return {pagmo::vector_double(18, -5), pagmo::vector_double(18, 5)};
  }
};

// ns of optimiser work per evaluation of an almost free fitness (18-D sphere, NP 30, 50 gens)
void BM_OptimiserOverheadPerEvaluation(benchmark::State& state) {
  double ours_ns = 0, pagmo_ns = 0;
  int n = 0;
  for (auto _ : state) {
    tune::TestFunction f("sphere", 18, -5, 5);
    tune::AlgorithmSettings s;
    s.seed = 1 + std::uint64_t(n);
    auto a = tune::make_algorithm(s);
    tune::ThreadPoolEvaluator e(1);
    auto t0 = Clock::now();
    const auto r = tune::run_optimisation(f, *a, e, s, {});
    ours_ns +=
        std::chrono::duration<double, std::nano>(Clock::now() - t0).count() / double(r.evaluations);
    state.PauseTiming();
    t0 = Clock::now();
    pagmo::population pop(pagmo::problem{PagmoSphere{}}, 30, unsigned(s.seed));
    pop = pagmo::de(50, 0.5, 0.9, 2u, 0, 0, unsigned(s.seed)).evolve(pop);
    pagmo_ns += std::chrono::duration<double, std::nano>(Clock::now() - t0).count() / 1530.0;
    benchmark::DoNotOptimize(pop.champion_f());
    ++n;
    state.ResumeTiming();
  }
  state.counters["urtrace_ns_per_eval"] = ours_ns / n;
  state.counters["pagmo_de_ns_per_eval"] = pagmo_ns / n;
  state.counters["ratio"] = ours_ns / pagmo_ns;
}
BENCHMARK(BM_OptimiserOverheadPerEvaluation)->Unit(benchmark::kMillisecond);

// evaluations per second of the paper-linear tuning problem with T threads, against the bare
// cost of the same rollouts one after another on one thread
void BM_TuningThroughput(benchmark::State& state) {
  const int threads = int(state.range(0));
  const Scenario s = load_scenario("paper-linear");
  const TrackingModel p = prepare_track(s, ControllerKind::Pdc);
  GainSpace space;
  space.bounds = s.tune.bounds_for(ControllerKind::Pdc);
  GainTuningProblem problem(s, p, Fitness::Iae, space);
  tune::ThreadPoolEvaluator e(threads);
  const auto workspace = problem.make_workspace();
  // one fixed batch of 60 candidates drawn in the box
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  const tune::Bounds b = problem.bounds();
  std::vector<tune::Vector> xs(60, tune::Vector(problem.dimension()));
  for (auto& x : xs)
    for (std::size_t j = 0; j < x.size(); ++j)
      x[j] = b.lower[j] + u(rng) * (b.upper[j] - b.lower[j]);
  std::vector<double> f;
  double wall = 0, bare = 0;
  for (auto _ : state) {
    auto t0 = Clock::now();
    e.evaluate(problem, xs, f);
    wall += std::chrono::duration<double>(Clock::now() - t0).count();
    state.PauseTiming();
    t0 = Clock::now();
    for (const auto& x : xs) benchmark::DoNotOptimize(problem.fitness(x.data(), *workspace));
    bare += std::chrono::duration<double>(Clock::now() - t0).count();
    state.ResumeTiming();
  }
  const double n = double(state.iterations()) * double(xs.size());
  state.counters["evals_per_s"] = n / wall;
  state.counters["bare_evals_per_s"] = n / bare;
  // 1.0 means: wall time per evaluation = bare rollout cost / threads
  state.counters["parallel_efficiency"] = (bare / threads) / wall;
}
BENCHMARK(BM_TuningThroughput)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// Where the two-thread efficiency goes, on two sets of 240 paper-linear candidates: drawn in the
// box (most diverge early: a first generation) and the hand gains scaled by U[0.8, 1.2] each (all
// complete: a late generation). In one run:
//  - bare: every candidate after another on one thread (the reference cost);
//  - free: two threads taking candidates from one shared counter until all are done, one join at
//    the end: the machine's own ceiling for two rollouts at once (caches, memory, clock);
//  - pool: the ThreadPoolEvaluator in batches of 30 (one generation each), as a tuning runs.
// Efficiency = (bare / 2) / wall; what pool loses against free is the generation barrier (a
// worker idles while the other finishes the batch's last rollout) and the dispatch.
void BM_ParallelEfficiencyBreakdown(benchmark::State& state) {
  const bool late = state.range(0) == 1;
  const Scenario s = load_scenario("paper-linear");
  const TrackingModel p = prepare_track(s, ControllerKind::Pdc);
  GainSpace space;
  space.bounds = s.tune.bounds_for(ControllerKind::Pdc);
  space.base = s.gains.at(ControllerKind::Pdc);
  GainTuningProblem problem(s, p, Fitness::Iae, space);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(0, 1);
  const tune::Bounds b = problem.bounds();
  const tune::Vector hand = space.vector_from(space.base);
  std::vector<tune::Vector> xs(240, tune::Vector(problem.dimension()));
  for (auto& x : xs)
    for (std::size_t j = 0; j < x.size(); ++j)
      x[j] = late ? std::clamp(hand[j] * (0.8 + 0.4 * u(rng)), b.lower[j], b.upper[j])
                  : b.lower[j] + u(rng) * (b.upper[j] - b.lower[j]);
  const auto seconds = [](auto&& work) {
    const auto t0 = Clock::now();
    work();
    return std::chrono::duration<double>(Clock::now() - t0).count();
  };
  std::vector<std::unique_ptr<tune::Workspace>> ws;
  ws.push_back(problem.make_workspace());
  ws.push_back(problem.make_workspace());
  tune::ThreadPoolEvaluator pool(2);
  double bare = 0, free = 0, pooled = 0;
  std::vector<double> f;
  for (auto _ : state) {
    bare += seconds([&] {
      for (const auto& x : xs) benchmark::DoNotOptimize(problem.fitness(x.data(), *ws[0]));
    });
    free += seconds([&] {
      std::atomic<std::size_t> next{0};
      auto work = [&](int w) {
        for (std::size_t i = next++; i < xs.size(); i = next++)
          benchmark::DoNotOptimize(problem.fitness(xs[i].data(), *ws[std::size_t(w)]));
      };
      std::thread other(work, 1);
      work(0);
      other.join();
    });
    pooled += seconds([&] {
      for (std::size_t g = 0; g < xs.size(); g += 30) {
        const std::vector<tune::Vector> batch(xs.begin() + std::ptrdiff_t(g),
                                              xs.begin() + std::ptrdiff_t(g + 30));
        pool.evaluate(problem, batch, f);
      }
    });
  }
  state.counters["bare_ms_per_rollout"] = 1e3 * bare / double(state.iterations() * xs.size());
  state.counters["free_efficiency"] = (bare / 2) / free;
  state.counters["pool_efficiency"] = (bare / 2) / pooled;
  state.counters["barrier_and_dispatch_share"] = (pooled - free) / pooled;
}
BENCHMARK(BM_ParallelEfficiencyBreakdown)
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kSecond)
    ->Iterations(3)
    ->UseRealTime();

}  // namespace
