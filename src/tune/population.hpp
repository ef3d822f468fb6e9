#pragma once
// The population bookkeeping our own algorithms share.

#include <nlohmann/json.hpp>

#include "random.hpp"
#include "urtrace/error.hpp"
#include "urtrace/tune/problem.hpp"

namespace urtrace::tune {

/// The problem's initial guesses, each checked against the dimension and the bounds.
inline std::vector<Vector> checked_guesses(const Problem& problem, const Bounds& b) {
  std::vector<Vector> guesses = problem.initial_guesses();
  for (const Vector& g : guesses) {
    if (g.size() != problem.dimension())
      throw Error(ErrorKind::Internal, "an initial guess does not match the problem's dimension");
    for (std::size_t j = 0; j < g.size(); ++j)
      if (!(g[j] >= b.lower[j] && g[j] <= b.upper[j]))
        throw Error(ErrorKind::Internal, "an initial guess lies outside the bounds");
  }
  return guesses;
}

struct PopulationState {
  std::vector<Vector> x;
  std::vector<double> f;
  Vector best_x;
  double best_f = kWorstFitness * 10;

  void note_best(const Vector& v, double fv) {
    if (fv < best_f || best_x.empty()) best_f = fv, best_x = v;
  }

  /// index of the best member
  std::size_t best_index() const {
    std::size_t b = 0;
    for (std::size_t i = 1; i < f.size(); ++i)
      if (f[i] < f[b]) b = i;
    return b;
  }

  // paper eq. (15): x = x_min + rand(0, 1) (x_max - x_min); the problem's initial guesses then
  // replace the first members (every member is still drawn, so the engine's stream is the same)
  void initialise(Problem& problem, BatchEvaluator& evaluator, Engine& engine, int np,
                  const Bounds& b) {
    if (b.lower.size() != problem.dimension() || b.upper.size() != problem.dimension())
      throw Error(ErrorKind::Internal, "bounds do not match the problem's dimension");
    x.assign(std::size_t(np), Vector(problem.dimension()));
    for (auto& v : x)
      for (std::size_t j = 0; j < v.size(); ++j)
        v[j] = b.lower[j] + uniform01(engine) * (b.upper[j] - b.lower[j]);
    const std::vector<Vector> guesses = checked_guesses(problem, b);
    for (std::size_t i = 0; i < guesses.size() && i < x.size(); ++i) x[i] = guesses[i];
    evaluator.evaluate(problem, x, f);
    for (std::size_t i = 0; i < x.size(); ++i) note_best(x[i], f[i]);
  }

  nlohmann::json save() const {
    return {{"x", x}, {"f", f}, {"best_x", best_x}, {"best_f", best_f}};
  }
  void restore(const nlohmann::json& j) {
    x = j.at("x").get<std::vector<Vector>>();
    f = j.at("f").get<std::vector<double>>();
    best_x = j.at("best_x").get<Vector>();
    best_f = j.at("best_f").get<double>();
  }
};

/// Midpoint-to-bound repair: a component outside [lo, hi] goes halfway between the parent's value
/// and the violated bound (keeps the trial inside without piling it up on the bound).
inline void repair(Vector& trial, const Vector& parent, const Bounds& b) {
  for (std::size_t j = 0; j < trial.size(); ++j) {
    if (trial[j] < b.lower[j]) trial[j] = (b.lower[j] + parent[j]) / 2;
    if (trial[j] > b.upper[j]) trial[j] = (b.upper[j] + parent[j]) / 2;
  }
}

}  // namespace urtrace::tune
