#include "urtrace/tune/driver.hpp"

#include <algorithm>
#include <cstdio>
#include <memory>
#include <thread>

#include "urtrace/error.hpp"
#include "urtrace/io/format.hpp"

namespace urtrace::tune {

void TuningRequest::validate() const {
  settings.validate();
  criteria.validate();
  if (threads < 0)
    throw_bad_setting("threads", "threads must be at least 1, got " + std::to_string(threads));
  if (resume && checkpoint.empty())
    throw_bad_setting("resume", "resume needs a checkpoint to continue from");
}

Tuning run_tuning(Problem& problem, const TuningRequest& request) {
  request.validate();
  const int threads =
      request.threads > 0 ? request.threads : std::max(1, int(std::thread::hardware_concurrency()));
  const std::optional<MpiTeam> team = request.team  ? request.team
                                      : request.mpi ? std::optional<MpiTeam>(*request.mpi)
                                                    : std::nullopt;
  if (team && !team->leading()) {
    // a member: the leader owns the algorithm, the checkpoint and every file
    serve_mpi(*team, problem, threads);
    Tuning worker;
    worker.worker = true;
    worker.ranks = team->world->size();
    return worker;
  }
  if (!request.checkpoint.empty()) {
    const bool exists = std::filesystem::exists(request.checkpoint);
    if (request.resume && !exists)
      throw_bad_setting("resume", "resume: no checkpoint at '" + request.checkpoint.string() + "'");
    if (!request.resume && exists)
      throw_bad_setting("checkpoint", "checkpoint: '" + request.checkpoint.parent_path().string() +
                                          "' already holds a tuning checkpoint: pass --resume "
                                          "(resume = true) to continue it, or choose another "
                                          "directory");
  }
  Tuning out;
  std::unique_ptr<BatchEvaluator> evaluator;
  MpiEvaluator* spread = nullptr;
  if (team) {
    auto mpi = std::make_unique<MpiEvaluator>(*team, threads, problem);
    spread = mpi.get();
    evaluator = std::move(mpi);
  } else {
    evaluator = std::make_unique<ThreadPoolEvaluator>(threads);
  }
  out.threads = evaluator->workers();
  auto algorithm = make_algorithm(request.settings);
  out.algorithm = algorithm->describe();

  RunOptions options;
  options.checkpoint = request.checkpoint;
  options.resume = request.resume;
  options.fingerprint = request.fingerprint;
  options.stop = request.stop;
  options.criteria = request.criteria;
  if (request.on_progress) {
    const long budget = request.settings.budget();
    const int generations = request.settings.generations;
    options.on_generation = [&request, budget, generations](const GenerationRecord& r) {
      Progress p;
      p.record = r;
      p.generations = generations;
      p.budget = budget;
      p.evaluations_per_s = r.elapsed_s > 0 ? double(r.evaluations) / r.elapsed_s : 0;
      p.seconds_left = p.evaluations_per_s > 0
                           ? double(std::max(0L, budget - r.evaluations)) / p.evaluations_per_s
                           : 0;
      request.on_progress(p);
    };
  }
  out.run = run_optimisation(problem, *algorithm, *evaluator, request.settings, options);
  // an open team's helpers joined as it ran
  out.ranks = spread ? spread->ranks() : 1;
  return out;
}

std::string text_hash(const std::string& text) {
  return text_fnv1a64(text);
}

}  // namespace urtrace::tune
