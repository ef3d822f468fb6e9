#pragma once
// The optimisation side of urtrace, in the style of pagmo2: a problem is a dimension, box bounds
// and a fitness that is a pure function of the decision vector; a batch evaluator computes the
// fitness of many vectors at once (a pool of threads here; MPI can replace it without touching
// the algorithms).

#include <atomic>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace urtrace::tune {

using Vector = std::vector<double>;

/// Fitness given to an evaluation that returned NaN or infinity: finite, and worse than any
/// real result, so the run goes on.
constexpr double kWorstFitness = 1e30;

struct Bounds {
  Vector lower, upper;
};

/// One worker's scratch state for a problem's evaluations (an mjData, say): made by the problem,
/// owned by whoever evaluates (each thread of a pool, an MPI rank), never shared.
struct Workspace {
  virtual ~Workspace() = default;
};

/// A minimisation problem: immutable while evaluated, so one instance serves every worker.
/// fitness() must be a pure function of x: evaluations may run on any worker, in any order, and a
/// seed must still give one result.
class Problem {
 public:
  virtual ~Problem() = default;
  virtual std::size_t dimension() const = 0;
  virtual Bounds bounds() const = 0;
  /// A fresh workspace for one worker (the default holds nothing).
  virtual std::unique_ptr<Workspace> make_workspace() const {
    return std::make_unique<Workspace>();
  }
  /// Fitness of x (dimension() values), using `workspace` (from make_workspace()) as scratch.
  virtual double fitness(const double* x, Workspace& workspace) const = 0;
  /// Decision vectors the initial population must contain (a user's starting point, say), each
  /// inside bounds(); they take the place of random members. Default: none.
  virtual std::vector<Vector> initial_guesses() const { return {}; }
  /// A fitness made of parts (a robust fitness: one rollout on each of several plants):
  /// fitness(x) = aggregate(part_fitness(x, 0), …, part_fitness(x, parts() − 1)), so that an
  /// evaluator may spread a batch's parts over its workers. Default: one part, the fitness.
  virtual int parts() const { return 1; }
  virtual double part_fitness(const double* x, int /*part*/, Workspace& workspace) const {
    return fitness(x, workspace);
  }
  /// The fitness of the parts' values `values[0 … parts() − 1]` (each sanitised).
  virtual double aggregate(const double* values) const { return values[0]; }
  /// The work the calling thread has done so far, in the problem's units (a gain tuning: its
  /// rollouts' steps), so that work another MPI rank did for a study part counts as the part's.
  /// Default: none counted.
  virtual long long work_done_on_this_thread() const { return 0; }
};

/// Evaluates a batch of decision vectors; result i belongs to xs[i] whatever the schedule.
class BatchEvaluator {
 public:
  virtual ~BatchEvaluator() = default;
  virtual int workers() const = 0;
  virtual void evaluate(Problem& problem, const std::vector<Vector>& xs,
                        std::vector<double>& fitness) = 0;
  /// Total evaluations so far.
  long evaluations() const { return evaluations_; }

 protected:
  long evaluations_ = 0;
};

/// The most worker threads a pool starts (a bound on what a typo can ask of the system).
constexpr int kMaxThreads = 1024;

/// A pool of `threads` workers (1 to kMaxThreads; Error(BadInput) "threads" otherwise, or when
/// the system refuses to start them), each with its own workspace of the problem it evaluates; the
/// calling thread is one of them.
class ThreadPoolEvaluator final : public BatchEvaluator {
 public:
  explicit ThreadPoolEvaluator(int threads);
  ~ThreadPoolEvaluator() override;
  ThreadPoolEvaluator(const ThreadPoolEvaluator&) = delete;
  ThreadPoolEvaluator& operator=(const ThreadPoolEvaluator&) = delete;
  int workers() const override;
  void evaluate(Problem& problem, const std::vector<Vector>& xs,
                std::vector<double>& fitness) override;

 private:
  void stop_workers();
  struct Pool;
  Pool* pool_ = nullptr;
  const Problem* bound_ = nullptr;  // the problem the workspaces were made for
  std::vector<std::unique_ptr<Workspace>> workspaces_;
};

/// Calls f(i, thread) once for every i in 0 … n − 1 on up to `threads` threads made for the call
/// (the calling thread among them, as thread 0; each takes the next index when it is free). The
/// first exception any call throws stops the others taking more and is rethrown here.
void parallel_for(std::size_t n, int threads, const std::function<void(std::size_t, int)>& f);

/// The same, each thread taking the next index from `next` (indices below n; others may take
/// from it too, as an MPI team's dispatcher does for its members' chunks). A thread the system
/// refuses stops the taking too, and its error is rethrown once the started threads end.
void parallel_for(std::atomic<std::size_t>& next, std::size_t n, int threads,
                  const std::function<void(std::size_t, int)>& f);

/// The calling thread's CPU time so far [s].
double thread_cpu_seconds();

/// Replaces NaN and infinities by kWorstFitness.
inline double sanitize_fitness(double f) {
  return std::isfinite(f) ? f : kWorstFitness;
}

/// Standard test functions (sphere, Rosenbrock, Rastrigin) of any dimension, for the tests and
/// benchmarks of the algorithms.
class TestFunction final : public Problem {
 public:
  TestFunction(std::string name, std::size_t dimension, double lower, double upper);
  std::size_t dimension() const override { return dimension_; }
  Bounds bounds() const override;
  double fitness(const double* x, Workspace& workspace) const override;
  const std::string& name() const { return name_; }

 private:
  std::string name_;
  std::size_t dimension_;
  double lower_, upper_;
};

}  // namespace urtrace::tune
