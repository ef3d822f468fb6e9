#include "urtrace/tune/algorithm.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "differential_evolution.hpp"
#include "pagmo_adapter.hpp"
#include "urtrace/error.hpp"
#include "urtrace/io/format.hpp"

namespace urtrace::tune {
namespace {

std::string num(double v) {
  return format_number(v, 6);
}

// the smallest population each algorithm can work with
int min_population(const std::string& name) {
  if (name == "pagmo-sade") return 7;  // pagmo's sade draws up to 6 others
  if (name == "pagmo-cmaes") return 5;
  if (name == "pagmo-pso" || name == "pagmo-sga") return 2;
  return 4;  // three distinct others besides the target
}

}  // namespace

const std::vector<std::string>& algorithm_names() {
  static const std::vector<std::string> names{
      "de", "de-best", "shade", "lshade", "pagmo-sade", "pagmo-pso", "pagmo-sga", "pagmo-cmaes"};
  return names;
}

void AlgorithmSettings::validate() const {
  (void)parse_algorithm(algorithm);
  const int min_np = min_population(algorithm);
  if (np < min_np)
    throw_bad_setting("np", "np: " + algorithm + " needs a population of at least " +
                                std::to_string(min_np) + ", got " + std::to_string(np));
  if (generations < 1)
    throw_bad_setting("generations",
                      "generations must be at least 1, got " + std::to_string(generations));
  if (!(cr >= 0 && cr <= 1)) throw_bad_setting("cr", "cr must lie in [0, 1], got " + num(cr));
  if (!(f > 0 && f <= 2)) throw_bad_setting("f", "f must lie in (0, 2], got " + num(f));
}

Sizing default_sizing(const std::string& algorithm) {
  if (algorithm == "lshade") return {18, 84};
  return {30, 50};
}

Sizing default_sizing(const std::string& algorithm, long evaluations) {
  Sizing size = default_sizing(algorithm);
  size.np =
      int(std::max<long>(min_population(algorithm), std::min<long>(size.np, evaluations / 2)));
  const long runs = std::lround(double(evaluations) / size.np);
  size.generations = int(std::clamp<long>(runs - 1, 1, std::numeric_limits<int>::max()));
  return size;
}

std::string parse_algorithm(const std::string& name) {
  for (const auto& n : algorithm_names())
    if (n == name) return n;
  std::string list;
  for (const auto& n : algorithm_names()) list += (list.empty() ? "" : ", ") + n;
  throw_bad_setting("algorithm", "unknown algorithm '" + name + "' (known: " + list + ")");
}

bool Algorithm::finished(long generations_done) const {
  return generations_done >= settings_.generations;
}

std::unique_ptr<Algorithm> make_algorithm(const AlgorithmSettings& s) {
  s.validate();
  if (s.algorithm == "de") return make_de(s, false);
  if (s.algorithm == "de-best") return make_de(s, true);
  if (s.algorithm == "shade") return make_shade(s, false);
  if (s.algorithm == "lshade") return make_shade(s, true);
  return make_pagmo(s);
}

}  // namespace urtrace::tune
