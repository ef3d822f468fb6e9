#include "urtrace/tune/problem.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <numbers>
#include <system_error>
#include <thread>

#include <time.h>

#include "urtrace/error.hpp"

namespace urtrace::tune {

// workers wait for a batch, take indices from a shared counter, and report when all are done;
// each result is stored at its index, so the schedule never changes the results
struct ThreadPoolEvaluator::Pool {
  std::mutex mutex;
  std::condition_variable start, done;
  std::vector<std::thread> threads;
  Problem* problem = nullptr;
  std::vector<std::unique_ptr<Workspace>>* workspaces = nullptr;
  const std::vector<Vector>* xs = nullptr;
  std::vector<double>* out = nullptr;  // one value per (candidate, part), candidate-major
  int parts = 1;
  std::atomic<std::size_t> next{0};
  int running = 0;
  long batch = 0;
  bool stop = false;

  void work(int worker) {
    const std::size_t n = xs->size() * std::size_t(parts);
    Workspace& w = *(*workspaces)[std::size_t(worker)];
    for (std::size_t i = next++; i < n; i = next++) {
      const double* x = (*xs)[i / std::size_t(parts)].data();
      (*out)[i] =
          sanitize_fitness(parts == 1 ? problem->fitness(x, w)
                                      : problem->part_fitness(x, int(i % std::size_t(parts)), w));
    }
  }

  void loop(int worker) {
    long seen = 0;
    while (true) {
      {
        std::unique_lock lock(mutex);
        start.wait(lock, [&] { return stop || batch != seen; });
        if (stop) return;
        seen = batch;
      }
      work(worker);
      std::lock_guard lock(mutex);
      if (--running == 0) done.notify_one();
    }
  }
};

ThreadPoolEvaluator::ThreadPoolEvaluator(int threads) {
  if (threads < 1 || threads > kMaxThreads)
    throw_bad_setting("threads", "threads must lie in [1, " + std::to_string(kMaxThreads) +
                                     "], got " + std::to_string(threads));
  pool_ = new Pool;
  try {
    for (int w = 1; w < threads; ++w) pool_->threads.emplace_back([this, w] { pool_->loop(w); });
  } catch (const std::system_error& e) {
    // the system refused a thread: stop the ones started, then say so
    const std::size_t started = pool_->threads.size() + 1;
    stop_workers();
    throw Error(ErrorKind::BadInput,
                "threads: the system started only " + std::to_string(started) + " of " +
                    std::to_string(threads) + " worker threads (" + e.what() + "): ask for fewer",
                "threads");
  }
}

void ThreadPoolEvaluator::stop_workers() {
  {
    std::lock_guard lock(pool_->mutex);
    pool_->stop = true;
  }
  pool_->start.notify_all();
  for (auto& t : pool_->threads) t.join();
  delete pool_;
  pool_ = nullptr;
}

ThreadPoolEvaluator::~ThreadPoolEvaluator() {
  stop_workers();
}

int ThreadPoolEvaluator::workers() const {
  return int(pool_->threads.size()) + 1;
}

void ThreadPoolEvaluator::evaluate(Problem& problem, const std::vector<Vector>& xs,
                                   std::vector<double>& fitness) {
  fitness.assign(xs.size(), 0.0);
  if (xs.empty()) return;
  const int parts = std::max(1, problem.parts());
  std::vector<double> values(xs.size() * std::size_t(parts), 0.0);
  // one workspace per worker, made once for each problem evaluated
  if (bound_ != &problem) {
    workspaces_.clear();
    for (int w = 0; w < workers(); ++w) workspaces_.push_back(problem.make_workspace());
    bound_ = &problem;
  }
  {
    std::lock_guard lock(pool_->mutex);
    pool_->problem = &problem;
    pool_->workspaces = &workspaces_;
    pool_->xs = &xs;
    pool_->out = parts == 1 ? &fitness : &values;
    pool_->parts = parts;
    pool_->next = 0;
    pool_->running = int(pool_->threads.size());
    ++pool_->batch;
  }
  pool_->start.notify_all();
  pool_->work(0);
  std::unique_lock lock(pool_->mutex);
  pool_->done.wait(lock, [&] { return pool_->running == 0; });
  if (parts > 1)
    for (std::size_t i = 0; i < xs.size(); ++i)
      fitness[i] = sanitize_fitness(problem.aggregate(values.data() + i * std::size_t(parts)));
  evaluations_ += long(xs.size());
}

double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

void parallel_for(std::size_t n, int threads, const std::function<void(std::size_t, int)>& f) {
  std::atomic<std::size_t> next{0};
  parallel_for(next, n, threads, f);
}

void parallel_for(std::atomic<std::size_t>& next, std::size_t n, int threads,
                  const std::function<void(std::size_t, int)>& f) {
  std::mutex failure_mutex;
  std::exception_ptr failure;
  const auto fail = [&] {
    const std::lock_guard lock(failure_mutex);
    if (!failure) failure = std::current_exception();
    next = n;  // nobody takes more
  };
  const auto work = [&](int thread) {
    try {
      for (std::size_t i; (i = next.fetch_add(1)) < n;) f(i, thread);
    } catch (...) {
      fail();
    }
  };
  std::vector<std::thread> pool;
  const int used = int(std::min<std::size_t>(std::size_t(std::max(threads, 1)), n));
  try {
    for (int t = 1; t < used; ++t) pool.emplace_back(work, t);
  } catch (...) {
    fail();  // the threads started still end
  }
  work(0);
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
}

TestFunction::TestFunction(std::string name, std::size_t dimension, double lower, double upper)
    : name_(std::move(name)), dimension_(dimension), lower_(lower), upper_(upper) {
  if (name_ != "sphere" && name_ != "rosenbrock" && name_ != "rastrigin")
    throw_bad_input("unknown test function '" + name_ + "'");
}

Bounds TestFunction::bounds() const {
  return {Vector(dimension_, lower_), Vector(dimension_, upper_)};
}

double TestFunction::fitness(const double* x, Workspace&) const {
  double f = 0;
  if (name_ == "sphere") {
    for (std::size_t i = 0; i < dimension_; ++i) f += x[i] * x[i];
  } else if (name_ == "rosenbrock") {
    for (std::size_t i = 0; i + 1 < dimension_; ++i)
      f += 100 * std::pow(x[i + 1] - x[i] * x[i], 2) + std::pow(1 - x[i], 2);
  } else {
    f = 10.0 * double(dimension_);
    for (std::size_t i = 0; i < dimension_; ++i)
      f += x[i] * x[i] - 10 * std::cos(2 * std::numbers::pi * x[i]);
  }
  return f;
}

}  // namespace urtrace::tune
