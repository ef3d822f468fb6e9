// pagmo2 2.18 behind urtrace's Algorithm interface. pagmo's de, sade, pso and cmaes have no batch
// evaluation in 2.18, so they evaluate one vector at a time, through the same BatchEvaluator (and
// so the same rollouts and counters) as urtrace's own algorithms.
//
// sade, sga and cmaes run one generation per evolve() call with their memory on, which continues
// exactly where the previous call stopped, and their whole state (algorithm, population, random
// engines) is saved with pagmo's Boost.Serialization support. pso is different: pagmo 2.18 re-reads
// positions from the population and does not serialise its velocities, so it runs all generations
// in one call; its history comes from the stream of evaluations and a resumed pso run starts again
// from its seed (with the same result).

#include "pagmo_adapter.hpp"

#include <sstream>

#include <pagmo/algorithm.hpp>
#include <pagmo/algorithms/cmaes.hpp>
#include <pagmo/algorithms/pso.hpp>
#include <pagmo/algorithms/sade.hpp>
#include <pagmo/algorithms/sga.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>
#include <pagmo/s11n.hpp>

#include "population.hpp"
#include "urtrace/error.hpp"

namespace urtrace::tune {

/// pagmo's view of a urtrace Problem: bounds and a fitness that goes through the evaluator.
struct PagmoProblem {
  Bounds box;
  Problem* problem = nullptr;
  BatchEvaluator* evaluator = nullptr;
  std::vector<double>* stream = nullptr;  // every fitness, in evaluation order
  std::vector<std::chrono::steady_clock::time_point>* times = nullptr;  // and when it ended

  pagmo::vector_double fitness(const pagmo::vector_double& x) const {
    if (!problem || !evaluator) throw Error(ErrorKind::Internal, "pagmo problem not attached");
    std::vector<double> f;
    evaluator->evaluate(*problem, {x}, f);
    if (stream) stream->push_back(f[0]);
    if (times) times->push_back(std::chrono::steady_clock::now());
    return {f[0]};
  }
  std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const {
    return {box.lower, box.upper};
  }
  std::string get_name() const { return "urtrace problem"; }
  template <typename Archive>
  void serialize(Archive& ar, unsigned) {
    ar& box.lower;
    ar& box.upper;
  }
};

}  // namespace urtrace::tune

PAGMO_S11N_PROBLEM_EXPORT(urtrace::tune::PagmoProblem)

namespace urtrace::tune {
namespace {

pagmo::algorithm make_uda(const AlgorithmSettings& s, int generations) {
  const unsigned seed = static_cast<unsigned>(s.seed);
  const unsigned gen = static_cast<unsigned>(generations);
  if (s.algorithm == "pagmo-sade")  // jDE (variant_adptv 1) on DE/rand/1/bin (variant 7)
    return pagmo::algorithm{pagmo::sade(gen, 7u, 1u, 0.0, 0.0, true, seed)};
  if (s.algorithm == "pagmo-pso")
    return pagmo::algorithm{pagmo::pso(gen, 0.7298, 2.05, 2.05, 0.5, 5u, 2u, 4u, false, seed)};
  if (s.algorithm == "pagmo-sga")
    return pagmo::algorithm{
        pagmo::sga(gen, .90, 1., 0.02, 1., 2u, "exponential", "polynomial", "tournament", seed)};
  if (s.algorithm == "pagmo-cmaes")
    return pagmo::algorithm{pagmo::cmaes(gen, -1, -1, -1, -1, 0.5, 0.0, 0.0, true, true, seed)};
  throw Error(ErrorKind::Internal, "not a pagmo algorithm: " + s.algorithm);
}

class PagmoAlgorithm final : public Algorithm {
 public:
  explicit PagmoAlgorithm(AlgorithmSettings s)
      : Algorithm(std::move(s)),
        one_call_(settings_.algorithm == "pagmo-pso"),
        algo_(make_uda(settings_, one_call_ ? settings_.generations : 1)) {}

  void initialise(Problem& problem, BatchEvaluator& evaluator) override {
    PagmoProblem udp;
    udp.box = problem.bounds();
    udp.problem = &problem;
    udp.evaluator = &evaluator;
    udp.stream = &stream_;
    udp.times = &times_;
    // pagmo's population draws its members uniformly in the bounds with its own seeded engine;
    // the problem's initial guesses complete it
    const std::vector<Vector> guesses = checked_guesses(problem, udp.box);
    const std::size_t k = std::min(guesses.size(), std::size_t(settings_.np));
    pop_ = pagmo::population(pagmo::problem{udp}, std::size_t(settings_.np) - k,
                             static_cast<unsigned>(settings_.seed));
    for (std::size_t i = 0; i < k; ++i) pop_.push_back(guesses[i]);
    track(pop_.get_f());
    refresh();
  }

  bool finished(long generations_done) const override {
    return one_call_ ? ran_ && generations_done >= settings_.generations
                     : Algorithm::finished(generations_done);
  }

  void evolve(Problem& problem, BatchEvaluator& evaluator) override {
    attach(problem, evaluator);
    if (!one_call_) {
      pop_ = algo_.evolve(pop_);
      track(pop_.get_f());
      refresh();
      return;
    }
    // pso: every generation in one call, then replay the generations from the stream
    if (!ran_) {
      replay_from_ = stream_.size();
      pop_ = algo_.evolve(pop_);
      ran_ = true;
      replay_.assign(stream_.begin() + std::ptrdiff_t(replay_from_), stream_.end());
      refresh();
    }
    const std::size_t np = std::size_t(settings_.np);
    const std::size_t g = replayed_++;
    const std::size_t end = std::min(replay_.size(), (g + 1) * np);
    x_ = pop_.get_x();
    f_.assign(replay_.begin() + std::ptrdiff_t(g * np), replay_.begin() + std::ptrdiff_t(end));
    // the generation's true end: its last evaluation in the stream, and when that ended
    if (replay_from_ + end > 0 && replay_from_ + end <= times_.size())
      end_ = GenerationEnd{long(replay_from_ + end), times_[replay_from_ + end - 1]};
    for (double v : f_) best_so_far_ = std::min(best_so_far_, v);
    best_f_ = g + 1 == std::size_t(settings_.generations) ? pop_.champion_f()[0] : best_so_far_;
  }

  const std::vector<Vector>& population() const override { return x_; }
  const std::vector<double>& fitness() const override { return f_; }
  const Vector& best_x() const override { return best_x_; }
  double best_f() const override { return best_f_; }

  nlohmann::json describe() const override {
    nlohmann::json j = {{"name", settings_.algorithm},
                        {"library", "pagmo2 2.18"},
                        {"pagmo", algo_.get_name()},
                        {"np", settings_.np},
                        {"generations", settings_.generations},
                        {"settings", algo_.get_extra_info()}};
    if (settings_.algorithm == "pagmo-sade")
      j["variant"] = "jDE (variant_adptv 1) on DE/rand/1/bin (variant 7), memory on";
    if (settings_.algorithm == "pagmo-cmaes") j["variant"] = "memory on, force_bounds on";
    return j;
  }

  bool resumable() const override { return !one_call_; }
  bool stoppable() const override { return !one_call_; }
  std::optional<GenerationEnd> replayed_generation_end() const override {
    return one_call_ ? end_ : std::nullopt;
  }

  nlohmann::json save() const override {
    if (one_call_) return {{"restart", true}};
    std::ostringstream s;
    {
      boost::archive::text_oarchive oa(s);
      oa << algo_ << pop_;
    }
    return {{"pagmo", s.str()}, {"best_x", best_x_}, {"best_f", best_f_}};
  }

  void restore(const nlohmann::json& j) override {
    if (one_call_) throw Error(ErrorKind::Internal, "pagmo-pso is not resumable mid-run");
    std::istringstream s(j.at("pagmo").get<std::string>());
    {
      boost::archive::text_iarchive ia(s);
      ia >> algo_ >> pop_;
    }
    best_x_ = j.at("best_x").get<Vector>();
    best_f_ = j.at("best_f").get<double>();
    refresh();
  }

 private:
  void attach(Problem& problem, BatchEvaluator& evaluator) {
    auto* udp = pop_.get_problem().extract<PagmoProblem>();
    udp->problem = &problem;
    udp->evaluator = &evaluator;
    udp->stream = &stream_;
    udp->times = &times_;
  }

  void track(const std::vector<pagmo::vector_double>& fs) {
    for (std::size_t i = 0; i < fs.size(); ++i)
      if (fs[i][0] < best_f_ || best_x_.empty()) best_f_ = fs[i][0], best_x_ = pop_.get_x()[i];
    best_so_far_ = best_f_;
  }

  void refresh() {
    x_ = pop_.get_x();
    f_.clear();
    for (const auto& f : pop_.get_f()) f_.push_back(f[0]);
    if (pop_.champion_f()[0] < best_f_ || best_x_.empty()) {
      best_f_ = pop_.champion_f()[0];
      best_x_ = pop_.champion_x();
    }
  }

  bool one_call_;
  pagmo::algorithm algo_;
  pagmo::population pop_;
  std::vector<Vector> x_;
  std::vector<double> f_;
  Vector best_x_;
  double best_f_ = kWorstFitness * 10, best_so_far_ = kWorstFitness * 10;
  std::vector<double> stream_, replay_;
  std::vector<std::chrono::steady_clock::time_point> times_;
  bool ran_ = false;
  std::size_t replayed_ = 0, replay_from_ = 0;
  std::optional<GenerationEnd> end_;
};

}  // namespace

std::unique_ptr<Algorithm> make_pagmo(const AlgorithmSettings& s) {
  return std::make_unique<PagmoAlgorithm>(s);
}

}  // namespace urtrace::tune
