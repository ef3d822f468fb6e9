#pragma once
// Population-based optimisers behind one interface: the paper's DE/rand/1/bin, DE/best/1/bin,
// SHADE, L-SHADE, and pagmo2's algorithms through an adapter. An algorithm takes its seed at
// construction, draws every random number in the calling thread, evaluates whole generations
// through a BatchEvaluator, and can save and restore its complete state (for checkpoints).

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "urtrace/tune/problem.hpp"

namespace urtrace::tune {

/// Settings of an optimisation run; validate() names the setting, the value and the limit.
struct AlgorithmSettings {
  std::string algorithm = "de";  ///< de, de-best, shade, lshade, pagmo-sade, pagmo-pso, ...
  int np = 30;                   ///< population size (paper Table 3)
  int generations = 50;          ///< generations after the initial population (paper Table 3)
  double cr = 0.9;               ///< crossover probability (de, de-best)
  double f = 0.5;                ///< scale factor (de, de-best)
  std::uint64_t seed = 1;
  void validate() const;
  /// Evaluations of a whole run: the initial population plus every generation.
  long budget() const { return long(np) * (generations + 1); }
};

/// urtrace's recommended tuner, the default wherever a user does not ask for one (the paper's
/// scenarios ask for the paper's DE): L-SHADE with a population of 18 (README "Tuning speed").
constexpr const char* kRecommendedAlgorithm = "lshade";

/// A population and generation count.
struct Sizing {
  int np = 30, generations = 50;
  /// Evaluations of a whole run: the initial population plus every generation.
  long budget() const { return long(np) * (generations + 1); }
};
/// An algorithm's own sizing, all at the paper's budget of 1530 evaluations: NP 18 × 85 for
/// lshade (measured fastest to good gains on both paper contours), NP 30 × 51 (paper Table 3)
/// for every other.
Sizing default_sizing(const std::string& algorithm);
/// An algorithm's own population at a budget of `evaluations`: default_sizing's NP (at most
/// half the budget, at least the algorithm's smallest), and as many generations as the budget
/// holds, rounded to the nearest (at least 1).
Sizing default_sizing(const std::string& algorithm, long evaluations);

/// Every name AlgorithmSettings::algorithm accepts.
const std::vector<std::string>& algorithm_names();
/// `name` if it is one of algorithm_names(); else Error(BadInput) listing them.
std::string parse_algorithm(const std::string& name);

class Algorithm {
 public:
  virtual ~Algorithm() = default;
  /// Draws the initial population uniformly in the bounds (paper eq. 15) and evaluates it.
  virtual void initialise(Problem& problem, BatchEvaluator& evaluator) = 0;
  /// One generation.
  virtual void evolve(Problem& problem, BatchEvaluator& evaluator) = 0;
  /// True once the algorithm has spent its budget (L-SHADE counts evaluations, not generations).
  virtual bool finished(long generations_done) const;
  virtual const std::vector<Vector>& population() const = 0;
  virtual const std::vector<double>& fitness() const = 0;
  /// The best decision vector seen and its fitness.
  virtual const Vector& best_x() const = 0;
  virtual double best_f() const = 0;
  /// The algorithm's parameters as they are reported in summaries.
  virtual nlohmann::json describe() const = 0;
  /// False if the state cannot be saved mid-run: a resumed run then starts again from the seed
  /// (and, being deterministic, ends with the same result).
  virtual bool resumable() const { return true; }
  /// False if evolve() runs every generation at once (pagmo-pso) and later calls only replay
  /// them: stopping criteria cannot then save anything, and are not checked.
  virtual bool stoppable() const { return true; }
  /// Where the generation an evolve() call only replayed really ended: the evaluations this
  /// algorithm had made by then (counted as the evaluator counts them) and when; nullopt for an
  /// algorithm that runs each generation in its own call (the run then reads the evaluator and
  /// the clock after the call).
  struct GenerationEnd {
    long evaluations = 0;
    std::chrono::steady_clock::time_point at;
  };
  virtual std::optional<GenerationEnd> replayed_generation_end() const { return std::nullopt; }
  /// Complete state (population, memories, random engine), exact to the last bit.
  virtual nlohmann::json save() const = 0;
  virtual void restore(const nlohmann::json& state) = 0;

 protected:
  explicit Algorithm(AlgorithmSettings settings) : settings_(std::move(settings)) {}
  AlgorithmSettings settings_;
};

/// The algorithm `settings.algorithm`; throws Error(BadInput) for unknown names or bad settings.
std::unique_ptr<Algorithm> make_algorithm(const AlgorithmSettings& settings);

}  // namespace urtrace::tune
