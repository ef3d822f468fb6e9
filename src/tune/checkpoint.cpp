#include "checkpoint.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "random.hpp"
#include "urtrace/error.hpp"
#include "urtrace/io/format.hpp"

namespace urtrace::tune {
namespace {

using nlohmann::json;

class Checker {
 public:
  explicit Checker(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& field, const std::string& what) const {
    throw_bad_setting("resume", "resume: the checkpoint '" + source_ +
                                    "' cannot be resumed: " + field + " " + what);
  }

  static std::string shown(const json& j) {
    std::string s = j.dump();
    if (s.size() > 60) s = s.substr(0, 57) + "...";
    return s;
  }

  const json& member(const json& j, const std::string& key, const std::string& path) const {
    if (!j.is_object()) fail(path, "must be an object, got " + shown(j));
    const auto it = j.find(key);
    if (it == j.end()) fail(join(path, key), "is missing");
    return *it;
  }

  double finite(const json& j, const std::string& path) const {
    if (!j.is_number() || !std::isfinite(j.get<double>()))
      fail(path, "must be a finite number, got " + shown(j));
    return j.get<double>();
  }

  long long whole(const json& j, const std::string& path, long long lo, long long hi) const {
    if (!j.is_number_integer()) fail(path, "must be a whole number, got " + shown(j));
    if (j.is_number_unsigned() && j.get<unsigned long long>() > (unsigned long long)hi)
      fail(path,
           "must lie in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + shown(j));
    const long long v = j.get<long long>();
    if (v < lo || v > hi)
      fail(path, "must lie in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
                     std::to_string(v));
    return v;
  }

  const json& array(const json& j, const std::string& path, std::size_t lo, std::size_t hi) const {
    if (!j.is_array()) fail(path, "must be an array, got " + shown(j));
    if (j.size() < lo || j.size() > hi)
      fail(path, "has " + std::to_string(j.size()) + " entries, the run needs " +
                     (lo == hi ? std::to_string(lo)
                               : "from " + std::to_string(lo) + " to " + std::to_string(hi)));
    return j;
  }

  // a decision vector of the problem's dimension inside its box
  Vector vector(const json& j, const std::string& path, const Bounds& b) const {
    array(j, path, b.lower.size(), b.lower.size());
    Vector v;
    for (std::size_t i = 0; i < j.size(); ++i) {
      const std::string p = path + "[" + std::to_string(i) + "]";
      const double x = finite(j[i], p);
      if (x < b.lower[i] || x > b.upper[i])
        fail(p, "= " + format_number(x) + " lies outside the bounds [" + format_number(b.lower[i]) +
                    ", " + format_number(b.upper[i]) + "]");
      v.push_back(x);
    }
    return v;
  }

  std::vector<double> numbers(const json& j, const std::string& path, std::size_t n) const {
    array(j, path, n, n);
    std::vector<double> v;
    for (std::size_t i = 0; i < j.size(); ++i)
      v.push_back(finite(j[i], path + "[" + std::to_string(i) + "]"));
    return v;
  }

  void engine(const json& j, const std::string& path) const {
    if (!j.is_string()) fail(path, "must be a random-engine state, got " + shown(j));
    std::istringstream s(j.get<std::string>());
    Engine e;
    s >> e;
    std::string rest;
    if (s.fail() || (s >> rest))
      fail(path, "is not a random-engine state (312 numbers and an index), got " + shown(j));
  }

  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }

 private:
  std::string source_;
};

// the fitness of every member, on as many threads as the machine has (each its own workspace)
std::vector<double> evaluate_members(const Problem& problem, const std::vector<Vector>& members) {
  std::vector<double> f(members.size());
  const std::size_t threads = std::clamp<std::size_t>(std::thread::hardware_concurrency(), 1,
                                                      std::max<std::size_t>(members.size(), 1));
  std::vector<std::thread> pool;
  std::vector<std::exception_ptr> errors(threads);
  for (std::size_t t = 0; t < threads; ++t)
    pool.emplace_back([&, t] {
      try {
        const auto workspace = problem.make_workspace();
        for (std::size_t i = t; i < members.size(); i += threads)
          f[i] = sanitize_fitness(problem.fitness(members[i].data(), *workspace));
      } catch (...) {
        errors[t] = std::current_exception();
      }
    });
  for (auto& t : pool) t.join();
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
  return f;
}

}  // namespace

void validate_checkpoint_header(const json& cp, const std::filesystem::path& source) {
  const Checker c(source.string());
  const json& f = c.member(cp, "fingerprint", "");
  for (const char* key : {"settings", "problem"})
    if (const json& v = c.member(f, key, "fingerprint"); !v.is_object() && !v.is_null())
      c.fail(std::string("fingerprint.") + key, "must be an object");
}

void validate_checkpoint(const json& cp, const AlgorithmSettings& settings, const Problem& problem,
                         const std::filesystem::path& source) {
  const Checker c(source.string());
  const Bounds box = problem.bounds();
  const std::size_t np = std::size_t(settings.np);
  const long budget = settings.budget();
  const bool ours = settings.algorithm == "de" || settings.algorithm == "de-best" ||
                    settings.algorithm == "shade" || settings.algorithm == "lshade";

  // the run's progress: one record a generation; L-SHADE's population shrinks, so it runs more
  // generations than `generations` on the same budget (each at least one evaluation)
  const std::size_t most_records = settings.algorithm == "lshade"
                                       ? std::size_t(std::max(1L, budget - long(np) + 1))
                                       : std::size_t(settings.generations) + 1;
  const json& history = c.array(c.member(cp, "history", ""), "history", 1, most_records);
  long previous_evaluations = 0;
  double previous_best = INFINITY;
  for (std::size_t g = 0; g < history.size(); ++g) {
    const std::string p = "history[" + std::to_string(g) + "]";
    const json& r = history[g];
    c.whole(c.member(r, "generation", p), p + ".generation", long(g), long(g));
    const long ev = long(c.whole(c.member(r, "evaluations", p), p + ".evaluations",
                                 previous_evaluations + 1, ours ? budget : 100 * budget));
    // generation 0 evaluates the whole initial population; each later one at most NP members
    if (ours && g == 0 && ev != long(np))
      c.fail(p + ".evaluations",
             "= " + std::to_string(ev) +
                 ", but the initial population costs np = " + std::to_string(np) + " evaluations");
    if (ours && g > 0 && ev - previous_evaluations > long(np))
      c.fail(p + ".evaluations",
             "= " + std::to_string(ev) + " is more than np = " + std::to_string(np) +
                 " after the generation before's " + std::to_string(previous_evaluations));
    const double best = c.finite(c.member(r, "best", p), p + ".best");
    if (best > previous_best)
      c.fail(p + ".best", "= " + format_number(best) + " is worse than the generation before's " +
                              format_number(previous_best) + " (the best so far never worsens)");
    // the population's mean is never below the best so far, which is at most every member's
    const double mean = c.finite(c.member(r, "mean", p), p + ".mean");
    if (mean < best - 1e-12 * std::abs(best))
      c.fail(p + ".mean", "= " + format_number(mean) + " is below the best " + format_number(best) +
                              " (no member scores better than the best)");
    if (c.finite(c.member(r, "std", p), p + ".std") < 0) c.fail(p + ".std", "must not be negative");
    if (c.finite(c.member(r, "elapsed_s", p), p + ".elapsed_s") < 0)
      c.fail(p + ".elapsed_s", "must not be negative");
    previous_evaluations = ev, previous_best = best;
  }
  const long evaluations = long(c.whole(c.member(cp, "evaluations", ""), "evaluations",
                                        previous_evaluations, previous_evaluations));
  if (c.finite(c.member(cp, "elapsed_s", ""), "elapsed_s") < 0)
    c.fail("elapsed_s", "must not be negative");

  // the algorithm's state
  const json& a = c.member(cp, "algorithm", "");
  Vector best_x;
  double best_f = 0;
  std::vector<Vector> members;  // the population and the fitness values the checkpoint gives them
  std::vector<double> member_f;
  if (ours) {
    const json& pop = c.member(a, "population", "algorithm");
    const bool lshade = settings.algorithm == "lshade";
    const json& x = c.array(c.member(pop, "x", "algorithm.population"), "algorithm.population.x",
                            lshade ? std::min<std::size_t>(4, np) : np, np);
    for (std::size_t i = 0; i < x.size(); ++i)
      members.push_back(c.vector(x[i], "algorithm.population.x[" + std::to_string(i) + "]", box));
    const auto f =
        c.numbers(c.member(pop, "f", "algorithm.population"), "algorithm.population.f", x.size());
    member_f = f;
    best_x = c.vector(c.member(pop, "best_x", "algorithm.population"),
                      "algorithm.population.best_x", box);
    best_f =
        c.finite(c.member(pop, "best_f", "algorithm.population"), "algorithm.population.best_f");
    for (std::size_t i = 0; i < f.size(); ++i)
      if (f[i] < best_f)
        c.fail("algorithm.population.f[" + std::to_string(i) + "]",
               "= " + format_number(f[i]) + " is better than best_f = " + format_number(best_f));
    c.engine(c.member(a, "engine", "algorithm"), "algorithm.engine");
    const auto lo = c.numbers(c.member(a, "bounds_lower", "algorithm"), "algorithm.bounds_lower",
                              box.lower.size());
    const auto hi = c.numbers(c.member(a, "bounds_upper", "algorithm"), "algorithm.bounds_upper",
                              box.upper.size());
    if (lo != box.lower || hi != box.upper)
      c.fail("algorithm.bounds_lower/upper", "differ from the problem's bounds");
    if (settings.algorithm == "shade" || lshade) {
      const std::size_t memory = lshade ? 6 : np;
      const auto m_cr = c.numbers(c.member(a, "m_cr", "algorithm"), "algorithm.m_cr", memory);
      for (std::size_t i = 0; i < memory; ++i)
        if (!((m_cr[i] >= 0 && m_cr[i] <= 1) || (lshade && m_cr[i] == -1)))
          c.fail("algorithm.m_cr[" + std::to_string(i) + "]",
                 "= " + format_number(m_cr[i]) + " must lie in [0, 1]" +
                     (lshade ? " (or be -1, terminal)" : ""));
      const auto m_f = c.numbers(c.member(a, "m_f", "algorithm"), "algorithm.m_f", memory);
      for (std::size_t i = 0; i < memory; ++i)
        if (!(m_f[i] > 0 && m_f[i] <= 1))
          c.fail("algorithm.m_f[" + std::to_string(i) + "]",
                 "= " + format_number(m_f[i]) + " must lie in (0, 1]");
      c.whole(c.member(a, "k", "algorithm"), "algorithm.k", 0, long(memory) - 1);
      const std::size_t archive_max = lshade ? std::size_t(std::lround(2.6 * double(np))) : np;
      const json& arc =
          c.array(c.member(a, "archive", "algorithm"), "algorithm.archive", 0, archive_max);
      for (std::size_t i = 0; i < arc.size(); ++i)
        c.vector(arc[i], "algorithm.archive[" + std::to_string(i) + "]", box);
      c.whole(c.member(a, "evaluations", "algorithm"), "algorithm.evaluations", evaluations,
              evaluations);
    }
  } else {
    // pagmo's algorithms: their state is pagmo's own archive; read it into a scratch instance
    best_x = c.vector(c.member(a, "best_x", "algorithm"), "algorithm.best_x", box);
    best_f = c.finite(c.member(a, "best_f", "algorithm"), "algorithm.best_f");
    const auto scratch = make_algorithm(settings);
    try {
      scratch->restore(a);
    } catch (const std::exception& e) {
      c.fail("algorithm.pagmo", std::string("does not read back as pagmo's state: ") + e.what());
    }
    if (scratch->population().size() != np)
      c.fail("algorithm.pagmo", "holds a population of " +
                                    std::to_string(scratch->population().size()) +
                                    ", the run's np is " + std::to_string(np));
    for (std::size_t i = 0; i < np; ++i) {
      if (scratch->population()[i].size() != box.lower.size())
        c.fail("algorithm.pagmo", "holds members of the wrong dimension");
      if (!std::isfinite(scratch->fitness()[i]))
        c.fail("algorithm.pagmo", "holds a non-finite fitness");
      members.push_back(scratch->population()[i]);
      member_f.push_back(scratch->fitness()[i]);
    }
  }

  // the best so far is the history's, and is what its vector scores (fitness is a pure function
  // of x: this evaluation, outside every counter, reproduces it bit for bit)
  const double history_best = history.back().at("best").get<double>();
  if (best_f != history_best)
    c.fail(ours ? "algorithm.population.best_f" : "algorithm.best_f",
           "= " + format_number(best_f, 17) + " differs from the history's best " +
               format_number(history_best, 17));
  const auto workspace = problem.make_workspace();
  const double actual = sanitize_fitness(problem.fitness(best_x.data(), *workspace));
  if (actual != best_f)
    c.fail(ours ? "algorithm.population.best_f" : "algorithm.best_f",
           "= " + format_number(best_f, 17) + " is not the fitness of its best_x, " +
               format_number(actual, 17));

  // every member's fitness is what the member scores: the population evaluated again (one
  // generation's cost, on every core, outside every counter)
  const std::vector<double> again = evaluate_members(problem, members);
  for (std::size_t i = 0; i < members.size(); ++i)
    if (again[i] != member_f[i])
      c.fail(
          (ours ? "algorithm.population.f[" : "algorithm.pagmo fitness[") + std::to_string(i) + "]",
          "= " + format_number(member_f[i], 17) + " is not the fitness of its member, " +
              format_number(again[i], 17));

  // last, what no field check can see (an edited engine state, a count that is plausible but
  // not the run's): the digest the run wrote over the whole checkpoint
  const auto digest = cp.find("digest_fnv1a64");
  if (digest == cp.end() || !digest->is_string())
    c.fail("digest_fnv1a64", "is missing (a checkpoint of an older urtrace): start the run anew");
  if (digest->get<std::string>() != checkpoint_digest(cp))
    c.fail("digest_fnv1a64", "= " + digest->get<std::string>() +
                                 " is not the digest of the "
                                 "checkpoint's content (" +
                                 checkpoint_digest(cp) +
                                 "): it was edited or damaged after the run wrote it");
}

std::string checkpoint_digest(const json& checkpoint) {
  json body = checkpoint;
  body.erase("digest_fnv1a64");
  return text_fnv1a64(body.dump());
}

}  // namespace urtrace::tune
