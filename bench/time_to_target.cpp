// Time to good gains: every tuner at the paper's budget on paper-linear and paper-circular (PDC,
// IAE), several seeds, 2 threads, all in one run. The target of a contour is the paper's DE's
// median final fitness over the seeds of this same run; for each tuner and seed the table gives
// the evaluations and seconds until its best first reached the target, and its final fitness.
//
//   urtrace_time_to_target [--seeds N] [--threads T] [--contours a,b] [--tuners a,b:NP,...]
//                          [--csv FILE]
//
// A tuner is an algorithm name, at NP 30 × 51 generations (the paper's sizing), or NAME:NP at the
// same budget of 1530 evaluations (urtrace's recommended tuner is lshade:18, its default sizing).
//
// The evaluations are exact per seed; the seconds are wall time of this machine in this run. The
// table's ratios compare with the paper's DE in the same run.

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "urtrace/io/format.hpp"
#include "urtrace/scenario/tuning.hpp"
#include "urtrace/tune/driver.hpp"

namespace {

using namespace urtrace;

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= s.size()) {
    const std::size_t comma = s.find(',', start);
    out.push_back(s.substr(start, comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

bool req_is_pso(const std::string& tuner) {
  return tuner.substr(0, tuner.find(':')) == "pagmo-pso";
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct Run {
  std::vector<tune::GenerationRecord> history;
  double final_f = 0, seconds = 0;
  long evaluations = 0;
  int np = 30;
};

// evaluations and seconds at the end of the first generation whose best reached `target`.
// pagmo-pso runs all its generations in one pagmo call (README "Checkpoints"), so its history's
// counters are those at the end; its evaluations are then the generation's, and its seconds that
// share of the run's.
std::optional<std::pair<long, double>> reached(const Run& r, double target, bool one_call, int np) {
  for (const auto& g : r.history)
    if (g.best <= target) {
      if (!one_call) return std::make_pair(g.evaluations, g.elapsed_s);
      const long e = long(np) * (g.generation + 1);
      return std::make_pair(e, r.seconds * double(e) / double(r.evaluations));
    }
  return std::nullopt;
}

std::string fmt(double v, int digits = 3) {
  return std::isfinite(v) ? format_number(v, digits) : "—";
}

}  // namespace

int main(int argc, char** argv) {
  int seeds = 5, threads = 2;
  std::vector<std::string> contours{"paper-linear", "paper-circular"};
  std::vector<std::string> algorithms = tune::algorithm_names();
  const tune::Sizing recommended = tune::default_sizing(tune::kRecommendedAlgorithm);
  algorithms.push_back(std::string(tune::kRecommendedAlgorithm) + ":" +
                       std::to_string(recommended.np));
  std::string csv_path;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--seeds")
      seeds = std::atoi(v.c_str());
    else if (a == "--threads")
      threads = std::atoi(v.c_str());
    else if (a == "--contours")
      contours = split(v);
    else if (a == "--tuners")
      algorithms = split(v);
    else if (a == "--csv")
      csv_path = v;
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  if (std::find(algorithms.begin(), algorithms.end(), "de") == algorithms.end())
    algorithms.insert(algorithms.begin(), "de");  // the baseline of every ratio

  std::string csv =
      "contour,algorithm,seed,final_fitness,evaluations,seconds,target,evals_to_target,"
      "seconds_to_target\n";
  for (const std::string& name : contours) {
    const Scenario s = load_scenario(name);
    const TrackingModel p = prepare_track(s, ControllerKind::Pdc);
    GainSpace space;
    space.bounds = s.tune.bounds_for(ControllerKind::Pdc);
    space.base = s.gains.at(ControllerKind::Pdc);
    GainTuningProblem problem(s, p, Fitness::Iae, space);
    std::map<std::string, std::vector<Run>> runs;
    for (const std::string& algorithm : algorithms)
      for (int seed = 1; seed <= seeds; ++seed) {
        tune::TuningRequest req;
        const std::size_t colon = algorithm.find(':');
        req.settings.algorithm = algorithm.substr(0, colon);
        if (colon != std::string::npos) {  // the paper's budget, NP 30 × 51, with another NP
          req.settings.np = std::atoi(algorithm.c_str() + colon + 1);
          req.settings.generations = 1530 / req.settings.np - 1;
        }
        req.settings.seed = std::uint64_t(seed);
        req.threads = threads;
        const tune::Tuning t = tune::run_tuning(problem, req);
        runs[algorithm].push_back(
            {t.run.history, t.run.best_f, t.run.elapsed_s, t.run.evaluations, req.settings.np});
        std::fprintf(stderr, "%s %s seed %d: best %.4g, %ld evaluations, %.1f s\n", name.c_str(),
                     algorithm.c_str(), seed, t.run.best_f, t.run.evaluations, t.run.elapsed_s);
      }
    std::vector<double> de_final;
    for (const Run& r : runs["de"]) de_final.push_back(r.final_f);
    const double target = median(de_final);

    // the baseline: the paper's DE's whole run (its median seed reaches the target at its end)
    std::vector<double> de_seconds;
    for (const Run& r : runs["de"]) de_seconds.push_back(r.seconds);
    const double de_s = median(de_seconds);
    std::printf(
        "\n%s, PDC, IAE; target %.4g m·s (the paper DE's median final over %d seeds), "
        "%d threads\n\n",
        name.c_str(), target, seeds, threads);
    std::printf(
        "| algorithm | reached | evaluations to target: median [min, max] | seconds to "
        "target: median [min, max] | × DE's run | final IAE median [min, max] | s per "
        "run |\n|---|---|---|---|---|---|---|\n");
    for (const std::string& algorithm : algorithms) {
      std::vector<double> evals, secs, finals, whole;
      for (std::size_t k = 0; k < runs[algorithm].size(); ++k) {
        const Run& r = runs[algorithm][k];
        finals.push_back(r.final_f);
        whole.push_back(r.seconds);
        const auto hit = reached(r, target, req_is_pso(algorithm), r.np);
        csv += name + "," + algorithm + "," + std::to_string(k + 1) + "," +
               format_double(r.final_f) + "," + std::to_string(r.evaluations) + "," +
               format_double(r.seconds) + "," + format_double(target) + "," +
               (hit ? std::to_string(hit->first) : "") + "," +
               (hit ? format_double(hit->second) : "") + "\n";
        if (hit) evals.push_back(double(hit->first)), secs.push_back(hit->second);
      }
      // a seed that never reached the target counts as infinitely late in the medians
      std::vector<double> e_all = evals, s_all = secs;
      while (e_all.size() < finals.size()) e_all.push_back(INFINITY), s_all.push_back(INFINITY);
      auto range = [](const std::vector<double>& v) {
        if (v.empty()) return std::string("");
        return " [" + fmt(*std::min_element(v.begin(), v.end()), 4) + ", " +
               fmt(*std::max_element(v.begin(), v.end()), 4) + "]";
      };
      std::printf("| `%s` | %zu/%zu | %s%s | %s%s | %s | %s%s | %s |\n", algorithm.c_str(),
                  evals.size(), finals.size(), fmt(median(e_all), 4).c_str(), range(evals).c_str(),
                  fmt(median(s_all)).c_str(), range(secs).c_str(),
                  fmt(median(s_all) / de_s, 2).c_str(), fmt(median(finals)).c_str(),
                  range(finals).c_str(), fmt(median(whole)).c_str());
    }
  }
  if (!csv_path.empty()) std::ofstream(csv_path) << csv;
  return 0;
}
