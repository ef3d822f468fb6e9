// `urtrace paper`: the paper's claims tested over the seeds. Each claim gathers rank tests (a
// one-sided p for the claimed direction and one for the opposite) and deterministic conditions
// from what the tables found (Evidence); Holm's correction runs over each claim's own tests, and
// claim_verdict() reads the verdict off them.

#include <cmath>
#include <cstdio>
#include <map>

#include "study_writer.hpp"
#include "urtrace/metrics/statistics.hpp"
#include "urtrace/paper/study.hpp"

namespace urtrace {

const char* to_string(Verdict verdict) {
  switch (verdict) {
    case Verdict::Holds:
      return "holds";
    case Verdict::DoesNotHold:
      return "does not hold";
    case Verdict::Partly:
      return "partly";
    case Verdict::Equivalent:
      return "equivalent";
    case Verdict::Undetermined:
      return "undetermined";
  }
  return "?";
}

namespace {

enum class Reading { Supports, Contradicts, Equivalent, Undecided };

Reading read_test(const ClaimEvidence& e, double alpha, double min_effect) {
  if (e.deterministic) return e.satisfied ? Reading::Supports : Reading::Contradicts;
  const bool scaled = std::isfinite(e.effect_rel);
  const bool small = scaled && std::abs(e.effect_rel) < min_effect;
  if (e.p_holm <= alpha) return small ? Reading::Equivalent : Reading::Supports;
  if (e.p_reverse <= alpha) return small ? Reading::Equivalent : Reading::Contradicts;
  if (small && e.ci_rel_lo > -min_effect && e.ci_rel_hi < min_effect) return Reading::Equivalent;
  return Reading::Undecided;
}

const char* to_string(Reading r) {
  switch (r) {
    case Reading::Supports:
      return "supports";
    case Reading::Contradicts:
      return "contradicts";
    case Reading::Equivalent:
      return "below the minimal effect";
    case Reading::Undecided:
      return "undecided";
  }
  return "?";
}

}  // namespace

Verdict claim_verdict(const std::vector<ClaimEvidence>& evidence, double alpha, double min_effect,
                      std::string* reason) {
  int supports = 0, contradicts = 0, equivalent = 0, tests = 0, test_supports = 0;
  std::string detail;
  for (const ClaimEvidence& e : evidence) {
    const Reading r = read_test(e, alpha, min_effect);
    supports += r == Reading::Supports, contradicts += r == Reading::Contradicts;
    if (!e.deterministic) {
      ++tests;
      equivalent += r == Reading::Equivalent, test_supports += r == Reading::Supports;
    }
    if (!detail.empty()) detail += "; ";
    char buf[320];
    if (e.deterministic)
      std::snprintf(buf, sizeof buf, "%s: %s", e.what.c_str(), e.satisfied ? "yes" : "no");
    else if (std::isfinite(e.effect_rel))
      std::snprintf(buf, sizeof buf, "%s: p_holm %.3g, effect %+.3g %% [%+.3g, %+.3g] (n %d): %s",
                    e.what.c_str(), e.p_holm, 100 * e.effect_rel, 100 * e.ci_rel_lo,
                    100 * e.ci_rel_hi, e.n, to_string(r));
    else
      std::snprintf(buf, sizeof buf, "%s: p_holm %.3g (n %d): %s", e.what.c_str(), e.p_holm, e.n,
                    to_string(r));
    detail += buf;
  }
  if (reason) *reason = detail;
  const int n = int(evidence.size());
  if (contradicts > 0) return Verdict::DoesNotHold;
  if (n > 0 && supports == n) return Verdict::Holds;
  if (tests > 0 && equivalent == tests) return Verdict::Equivalent;
  if (test_supports > 0) return Verdict::Partly;
  return Verdict::Undetermined;
}

int observations_needed(double alpha, int tests, bool paired) {
  // the first step of Holm's procedure multiplies the smallest p by the number of tests
  const double target = alpha / std::max(tests, 1);
  for (int n = 1; n <= 60; ++n) {
    double p_min;
    if (paired) {
      p_min = std::pow(0.5, n);  // every difference the claimed way
    } else {
      double c = 1;  // C(2n, n)
      for (int k = 1; k <= n; ++k) c = c * (n + k) / k;
      p_min = 1 / c;
    }
    if (p_min <= target) return n;
  }
  return 61;
}

namespace paper {
namespace {

struct PendingTest {
  std::string what;
  // the arms' values per replicate (a paired test; arm_b empty for a test of differences alone)
  std::string arm_a, arm_b;
  std::vector<double> a, b;
  double p = 1, p_reverse = 1;
  int n = 0;
  bool deterministic = false, satisfied = false;
  // the median of the paired differences, its 95 % interval, and the better arm's median
  double effect = NAN, ci_lo = NAN, ci_hi = NAN, scale = NAN;
};

struct PendingClaim {
  std::string id, claim, section, figures, urtrace, test;
  std::string replicate = "seed";  ///< what the tests' observations are: seeds, scenes, ...
  std::string unit;                ///< the arms' values' unit, for the spread figure
  std::vector<PendingTest> tests;
};

// Wilcoxon signed-rank of the differences `d`, one-sided (claimed: below 0); `scale` the better
// arm's median, which makes the effect relative (NaN: no scale)
PendingTest wilcoxon_less(const std::string& what, const std::vector<double>& d,
                          double scale = NAN) {
  PendingTest t;
  t.what = what;
  t.p = wilcoxon_signed_rank(d, Alternative::Less).p;
  t.p_reverse = wilcoxon_signed_rank(d, Alternative::Greater).p;
  t.n = int(d.size());
  bool finite = !d.empty();
  for (double v : d) finite = finite && std::isfinite(v);
  if (finite) {
    const MedianInterval m = bootstrap_median_ci(d);
    t.effect = m.median, t.ci_lo = m.lo, t.ci_hi = m.hi;
  }
  t.scale = scale;
  return t;
}

// a < b, seed by seed: the arms of one seed share its initial population (the same seed gives
// the same draws to every fitness and tuner), so their differences are tested, not the two
// samples as if independent
PendingTest paired_less(const std::string& what, const std::vector<double>& a,
                        const std::vector<double>& b, const std::string& arm_a = "a",
                        const std::string& arm_b = "b") {
  std::vector<double> d;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) d.push_back(a[i] - b[i]);
  PendingTest t = wilcoxon_less(what, d, std::min(std::abs(median(a)), std::abs(median(b))));
  t.arm_a = arm_a, t.arm_b = arm_b, t.a = a, t.b = b;
  return t;
}

// a < the constant `value`, seed by seed
PendingTest paired_less(const std::string& what, const std::vector<double>& a, double value,
                        const std::string& arm_a = "a", const std::string& arm_b = "b") {
  return paired_less(what, a, std::vector<double>(a.size(), value), arm_a, arm_b);
}

PendingTest condition(const std::string& what, bool satisfied) {
  PendingTest t;
  t.what = what;
  t.deterministic = true, t.satisfied = satisfied;
  t.p = satisfied ? 0 : 1, t.p_reverse = satisfied ? 1 : 0;
  return t;
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string um(double m) {
  return fmt("%.3g", m * 1e6) + " um";
}

// c1, c2: DE under fitness `f` gives the least contour error on `contour`
PendingClaim least_error(Evidence& ev, const std::string& id, const std::string& contour,
                         const std::string& f, const char* section, const std::string& note = "") {
  auto& cells = ev.cells;
  const std::vector<std::string>& fitnesses = kFitnesses;
  PendingClaim c;
  c.id = id, c.section = section, c.figures = "table6, fig5";
  c.claim = "DE-" + upper(f) + " gives the least contour error on the " +
            (contour == "linear" ? std::string("linear") : std::string("non-linear (circular)")) +
            " contour";
  c.test =
      "Wilcoxon signed-rank of the per-seed ec_mean differences, one-sided, against each "
      "other fitness";
  std::string figs;
  for (const std::string& g : fitnesses) {
    figs += (figs.empty() ? "" : ", ") + upper(g) + " " + um(median(cells[contour][g].ec_mean));
    if (g != f)
      c.tests.push_back(paired_less(upper(f) + " < " + upper(g), cells[contour][f].ec_mean,
                                    cells[contour][g].ec_mean, upper(f), upper(g)));
  }
  c.urtrace = "median e_c mean: " + figs + note;
  c.unit = "mean e_c [m]";
  return c;
}

// c3: PDC-PID shows no overshoot (and settles: a joint still moving at the end is no clean step)
PendingClaim no_overshoot(Evidence& ev) {
  const std::vector<std::string>& contours = kContours;
  PendingClaim c;
  c.id = "c3", c.section = "§3", c.figures = "steps, fig9, fig10";
  c.claim = "PDC-PID shows no overshoot in its step response, and none once DE-tuned";
  c.test =
      "largest overshoot of any joint <= 0.1 % over the paper's configurations (ramps and true "
      "steps), over further targets and over the seeds' tuned gains; and no PDC joint still "
      "moving faster than 0.05 rad/s at the end";
  c.tests.push_back(condition("hand-gain PDC ramps " + fmt("%.3g", ev.hand_overshoot) + " %",
                              ev.hand_overshoot <= 0.1));
  c.tests.push_back(condition("hand-gain PDC true steps " + fmt("%.3g", ev.true_overshoot) + " %",
                              ev.true_overshoot <= 0.1));
  double targets = 0;
  for (double v : ev.target_overshoot) targets = std::max(targets, v);
  if (!ev.target_overshoot.empty())
    c.tests.push_back(condition("hand-gain PDC ramps to " +
                                    std::to_string(ev.target_overshoot.size()) +
                                    " further targets " + fmt("%.3g", targets) + " %",
                                targets <= 0.1));
  for (int k = 0; k < 2; ++k)
    c.tests.push_back(
        condition("DE-tuned (" + contours[k] + ") PDC " + fmt("%.3g", ev.tuned_overshoot[k]) + " %",
                  ev.tuned_overshoot[k] <= 0.1));
  c.tests.push_back(condition(std::to_string(ev.residual_rows) + " of " +
                                  std::to_string(ev.pdc_step_rows) +
                                  " PDC joint responses still moving at the end (largest " +
                                  fmt("%.3g", ev.residual_max) + " rad/s)",
                              ev.residual_rows == 0));
  c.urtrace = "largest PDC overshoot: hand ramps " + fmt("%.3g", ev.hand_overshoot) +
              " %, true steps " + fmt("%.3g", ev.true_overshoot) + " %, further targets " +
              fmt("%.3g", targets) + " %, DE-tuned linear " + fmt("%.3g", ev.tuned_overshoot[0]) +
              " %, circular " + fmt("%.3g", ev.tuned_overshoot[1]) + " %; " +
              std::to_string(ev.residual_rows) +
              " PDC joint responses still moving (TDC in the "
              "steps table)";
  return c;
}

// c4: the smallest contour error comes with the smallest torque
PendingClaim least_error_least_torque(Evidence& ev) {
  const std::vector<std::string>& contours = kContours;
  const std::vector<std::string>& fitnesses = kFitnesses;
  auto& cells = ev.cells;
  PendingClaim c;
  c.id = "c4", c.section = "§3", c.figures = "table6, fig8";
  c.claim = "the smallest contour error comes with the smallest torque";
  c.test =
      "Wilcoxon signed-rank, per contour, of the per-seed differences of the summed mean |tau| "
      "of the fitness with the smallest median e_c against each other fitness, one-sided";
  for (const std::string& contour : contours) {
    std::string best = fitnesses[0];
    for (const std::string& f : fitnesses)
      if (median(cells[contour][f].ec_mean) < median(cells[contour][best].ec_mean)) best = f;
    std::string figs;
    for (const std::string& f : fitnesses) {
      figs += (figs.empty() ? "" : ", ") + upper(f) + " " +
              fmt("%.4g", median(cells[contour][f].tau_sum)) + " N m";
      if (f != best)
        c.tests.push_back(paired_less(contour + ": torque " + upper(best) + " < " + upper(f),
                                      cells[contour][best].tau_sum, cells[contour][f].tau_sum,
                                      upper(best), upper(f)));
    }
    c.urtrace += (c.urtrace.empty() ? "" : "; ") + contour + ": least e_c " + upper(best) +
                 ", summed mean |tau| " + figs;
  }
  c.unit = "summed mean |τ| [N·m]";
  return c;
}

// c5: DE beats traditional tuning
PendingClaim beats_traditional(Evidence& ev) {
  const std::vector<std::string>& contours = kContours;
  auto& cells = ev.cells;
  auto& zn_iae = ev.zn_iae;
  auto& hand_iae = ev.hand_iae;
  PendingClaim c;
  c.id = "c5", c.section = "§1, §4", c.figures = "compare_traditional";
  c.claim = "DE beats traditional tuning (especially on the non-linear contour)";
  c.test =
      "Wilcoxon signed-rank of DE's IAE minus the method's, one-sided; and of DE's relative gain "
      "over the better traditional method, the line's minus the circle's (the circle's larger)";
  std::map<std::string, std::vector<double>> gain;  // 1 - DE / the better traditional, per seed
  for (const std::string& contour : contours) {
    for (const auto& [name, value] : std::vector<std::pair<std::string, double>>{
             {"Ziegler-Nichols", zn_iae[contour]}, {"hand gains", hand_iae[contour]}}) {
      c.tests.push_back(
          paired_less(contour + ": DE < " + name, cells[contour]["iae"].iae, value, "DE", name));
    }
    const double traditional = std::min(zn_iae[contour], hand_iae[contour]);
    for (double v : cells[contour]["iae"].iae) gain[contour].push_back(1 - v / traditional);
    c.urtrace += (c.urtrace.empty() ? "" : "; ") + contour + " IAE: DE median " +
                 fmt("%.3g", median(cells[contour]["iae"].iae)) + ", ZN " +
                 fmt("%.3g", zn_iae[contour]) + ", hand " + fmt("%.3g", hand_iae[contour]) + " m s";
  }
  // "especially on the non-linear contour": the seeds' relative gains, the line's below the
  // circle's (a difference of ratios: no further scale)
  c.tests.push_back(paired_less("DE's gain larger on the circle", gain["linear"], gain["circular"],
                                "linear", "circular"));
  c.tests.back().scale = NAN;
  c.urtrace += "; DE's median gain over the better traditional method: linear " +
               fmt("%.3g", 100 * median(gain["linear"])) + " %, circular " +
               fmt("%.3g", 100 * median(gain["circular"])) + " %";
  c.unit = "IAE [m s] (the last: DE's relative gain)";
  return c;
}

// c6: DE tunes better than PSO and GA, as the paper's §1 says after its ref. [8] (the ranking of
// PSO over GA is that reference's, not the paper's)
PendingClaim de_pso_ga(Evidence& ev) {
  auto& by_tuner = ev.by_tuner;
  PendingClaim c;
  c.id = "c6", c.section = "§1 (after ref. [8])", c.figures = "compare_tuners, fig_tuners";
  c.claim = "DE gives better PDC-PID gains than PSO and GA";
  c.test = "Wilcoxon signed-rank of the per-seed differences of the best IAE, one-sided";
  c.tests.push_back(paired_less("DE < PSO", by_tuner["de"], by_tuner["pagmo-pso"], "DE", "PSO"));
  c.tests.push_back(paired_less("DE < GA", by_tuner["de"], by_tuner["pagmo-sga"], "DE", "GA"));
  c.unit = "best IAE [m s]";
  for (const std::string& a : paper_compared_tuners())
    c.urtrace += (c.urtrace.empty() ? "median best IAE: " : ", ") + a + " " +
                 fmt("%.3g", median(by_tuner[a]));
  return c;
}

// c7: the DE-tuned APF gives the smoothest collision-free path
PendingClaim smoothest_path(Evidence& ev) {
  auto& energy_diff = ev.energy_diff;
  auto& de_scenes_ok = ev.de_scenes_ok;
  PendingClaim c;
  c.id = "c7", c.section = "§2.2, §4", c.figures = "apf_scenes, fig12";
  c.claim = "the DE-tuned APF gives the smoothest collision-free path";
  c.test =
      "Wilcoxon signed-rank over random scenes of the bending energy (DE minus Table 7; "
      "a path that collides or stops short counts as infinitely rough), one-sided; "
      "and every DE path collision-free";
  c.tests.push_back(wilcoxon_less("DE smoother than Table 7", energy_diff));
  c.tests.back().arm_a = "DE - Table 7", c.tests.back().a = energy_diff;
  c.replicate = "scene", c.unit = "bending energy [rad²/m]";
  c.tests.push_back(condition("every DE-tuned path reaches its goal collision-free", de_scenes_ok));
  std::vector<double> finite;
  for (double v : energy_diff)
    if (std::isfinite(v)) finite.push_back(v);
  c.urtrace = "bending energy DE - Table 7 over " + std::to_string(energy_diff.size()) +
              " scenes: median " +
              (finite.empty() ? std::string("n/a") : fmt("%.3g", median(energy_diff))) + " rad^2/m";
  return c;
}

// c8: DE tuning of the APF is cheap
PendingClaim cheap_apf_tuning(Study& st) {
  const int S = st.seeds;
  const PaperBudget& b = st.budget;
  PendingClaim c;
  c.id = "c8", c.section = "§2.2, §4", c.figures = "table7, fig11";
  c.claim = "DE tuning of the APF is cheap";
  c.test = "median APF tuning time < 1 s and < 5 % of a gain tuning's at the same budget";
  std::vector<double> apf, gains;
  for (int seed = 1; seed <= S; ++seed) {
    apf.push_back(st.summary(seed_part("apf-tune", seed))["tuning"]["elapsed_s"].get<double>());
    gains.push_back(st.summary(tune_name("linear", "iae", "de", "pdc", seed))["tuning"]["elapsed_s"]
                        .get<double>());
  }
  const double ma = median(apf), mg = median(gains);
  c.tests.push_back(condition("APF tuning " + fmt("%.3g", ma) + " s < 1 s", ma < 1));
  c.tests.push_back(
      condition("< 5 % of a linear gain tuning (" + fmt("%.3g", mg) + " s)", ma < 0.05 * mg));
  c.urtrace = "median APF tuning " + fmt("%.3g", ma) + " s (" +
              std::to_string(b.apf_np * (b.apf_generations + 1)) + " plans), linear gain tuning " +
              fmt("%.3g", mg) + " s";
  return c;
}

// c9: PDC-APF follows the contour more closely than the APF alone, over placements of the sphere
PendingClaim pdc_apf_closer(Evidence& ev) {
  const std::vector<double>& clearance = ev.pdcapf_clearance;
  PendingClaim c;
  c.id = "c9", c.section = "§3 (Figs. 14-15)", c.figures = "fig14_15_cases, fig14, fig15";
  c.claim =
      "PDC-APF follows the contour more closely than the APF alone while avoiding the "
      "obstacle";
  c.test =
      "Wilcoxon signed-rank over the sphere's placements of PDC-APF's mean deviation over the "
      "APF's arc minus the APF's, one-sided; and the whole arm clear of the sphere at every "
      "placement";
  c.replicate = "placement", c.unit = "mean deviation over the arc [m]";
  c.tests.push_back(paired_less("PDC-APF closer than the APF alone", ev.pdcapf_arc_mean,
                                ev.apf_arc_mean, "PDC-APF", "APF alone"));
  const double cmin = *std::min_element(clearance.begin(), clearance.end());
  const long clear =
      std::count_if(clearance.begin(), clearance.end(), [](double v) { return v > 0; });
  c.tests.push_back(condition(
      "PDC-APF's whole arm clear of the sphere at " + std::to_string(clear) + " of " +
          std::to_string(clearance.size()) + " placements (min " + fmt("%.3g", cmin * 1e3) + " mm)",
      clear == long(clearance.size())));
  c.urtrace = "mean deviation over the arc: PDC-APF median " +
              fmt("%.3g", median(ev.pdcapf_arc_mean) * 1e3) + " mm, APF alone " +
              fmt("%.3g", median(ev.apf_arc_mean) * 1e3) + " mm, over " +
              std::to_string(clearance.size()) + " placements; whole-arm clearance PDC-APF min " +
              fmt("%.3g", cmin * 1e3) + " mm";
  return c;
}

// c10: Fig. 15's statement as the paper writes it: the obstacle's distance to the arm is largest
// under PDC-PID, smaller under the APF, smallest under PDC-APF
PendingClaim fig15_distances(Evidence& ev) {
  PendingClaim c;
  c.id = "c10", c.section = "§3 (Fig. 15)", c.figures = "fig14_15_cases, fig15";
  c.claim =
      "the arm's distance to the obstacle is larger under PDC-PID than under the APF, and "
      "larger under the APF than under PDC-APF (Fig. 15's text)";
  c.test =
      "Wilcoxon signed-rank over the sphere's placements of the whole-arm clearances, "
      "one-sided: APF below PDC-PID, PDC-APF below the APF";
  c.replicate = "placement", c.unit = "whole-arm clearance [m]";
  c.tests.push_back(paired_less("APF nearer than PDC-PID", ev.apf_clearance, ev.ignore_clearance,
                                "APF alone", "PDC-PID"));
  c.tests.push_back(paired_less("PDC-APF nearer than the APF", ev.pdcapf_clearance,
                                ev.apf_clearance, "PDC-APF", "APF alone"));
  c.urtrace = "median whole-arm clearance: PDC-PID ignoring the sphere " +
              fmt("%.3g", median(ev.ignore_clearance) * 1e3) + " mm (below 0: through it), APF " +
              fmt("%.3g", median(ev.apf_clearance) * 1e3) + " mm, PDC-APF " +
              fmt("%.3g", median(ev.pdcapf_clearance) * 1e3) + " mm";
  return c;
}

}  // namespace

namespace {

// a claim's p: the largest of its tests' (an intersection-union test: the claim needs every one
// of them, so none is corrected inside the claim); NaN for a claim of conditions only
double claim_p(const PendingClaim& c) {
  double p = NAN;
  for (const PendingTest& t : c.tests)
    if (!t.deterministic) p = std::isnan(p) ? t.p : std::max(p, t.p);
  return p;
}

// Holm over the claims' p: each claim's step-down factor m - rank (1-based rank among the m
// claims with tests, ascending p), and its adjusted p
struct ClaimCorrection {
  double factor = 1, p_holm = NAN;
};
std::vector<ClaimCorrection> holm_over_claims(const std::vector<PendingClaim>& claims) {
  std::vector<ClaimCorrection> out(claims.size());
  std::vector<std::size_t> tested;
  for (std::size_t i = 0; i < claims.size(); ++i)
    if (!std::isnan(claim_p(claims[i]))) tested.push_back(i);
  std::stable_sort(tested.begin(), tested.end(), [&](std::size_t x, std::size_t y) {
    return claim_p(claims[x]) < claim_p(claims[y]);
  });
  double running = 0;
  for (std::size_t r = 0; r < tested.size(); ++r) {
    ClaimCorrection& c = out[tested[r]];
    c.factor = double(tested.size() - r);
    running = std::max(running, std::min(1.0, c.factor * claim_p(claims[tested[r]])));
    c.p_holm = running;
  }
  return out;
}

json nullable(double v) {
  return std::isfinite(v) ? json(v) : json();
}

}  // namespace

json write_claims(Study& st, Evidence& ev, double alpha, double min_effect) {
  std::vector<PendingClaim> claims;
  claims.push_back(least_error(ev, "c1", "linear", "ise", "§3-4"));
  claims.push_back(
      least_error(ev, "c2", "circular", "iae", "§3-4",
                  "; the paper's own Table 6 shows MSDAE, not IAE, least on the circle"));
  claims.push_back(no_overshoot(ev));
  claims.push_back(least_error_least_torque(ev));
  claims.push_back(beats_traditional(ev));
  claims.push_back(de_pso_ga(ev));
  claims.push_back(smoothest_path(ev));
  claims.push_back(cheap_apf_tuning(st));
  claims.push_back(pdc_apf_closer(ev));
  claims.push_back(fig15_distances(ev));
  // each claim's values per replicate and arm, as decided on (the spread figures)
  for (const PendingClaim& c : claims) {
    Table t;
    t.header = {"test", "arm", "replicate", "value"};
    json facet_labels = json::object();
    for (const PendingTest& pt : c.tests) {
      if (pt.deterministic || pt.a.empty()) continue;
      facet_labels[pt.what] = pt.what + " (arms)";
      for (std::size_t i = 0; i < pt.a.size(); ++i) {
        const std::string rep = c.replicate + " " + std::to_string(i + 1);
        t.rows.push_back({pt.what, pt.arm_a, rep, num(pt.a[i])});
        if (i < pt.b.size()) t.rows.push_back({pt.what, pt.arm_b, rep, num(pt.b[i])});
      }
    }
    if (t.rows.empty()) continue;
    st.figure("spread_" + c.id, c.id + ": the values it is decided on",
              "per " + c.replicate + " (one line each) the value of each arm of every test of " +
                  c.id +
                  ", paired as the test pairs them; a missing point is an infinite value "
                  "(a path that collides or stops short)",
              "urtrace paper --out DIR", t,
              {{"type", "paired"},
               {"x", "arm"},
               {"y", {"value"}},
               {"group", "replicate"},
               {"facet", "test"},
               {"facet_labels", facet_labels},
               {"x_label", "arm"},
               {"y_label", c.unit}});
  }
  const std::vector<ClaimCorrection> holm = holm_over_claims(claims);
  int family = 0;
  for (const ClaimCorrection& h : holm) family += !std::isnan(h.p_holm);
  json claims_json = json::array();
  Table claims_table;
  claims_table.header = {"id",     "claim",  "section",    "urtrace", "test",  "n",       "p",
                         "p_holm", "effect", "effect_rel", "ci_lo",   "ci_hi", "verdict", "reason"};
  for (std::size_t i = 0; i < claims.size(); ++i) {
    const PendingClaim& c = claims[i];
    const double p = claim_p(c), factor = holm[i].factor;
    std::vector<ClaimEvidence> evidence;
    const PendingTest* deciding = nullptr;  // the test whose p is the claim's
    int n = 0;
    for (const PendingTest& t : c.tests) {
      ClaimEvidence e;
      e.what = t.what, e.n = t.n;
      if (t.deterministic) {
        e.deterministic = true, e.satisfied = t.satisfied;
      } else {
        e.p_holm = std::min(1.0, t.p * factor), e.p_reverse = std::min(1.0, t.p_reverse * factor);
        if (std::isfinite(t.scale) && t.scale > 0)
          e.effect_rel = t.effect / t.scale, e.ci_rel_lo = t.ci_lo / t.scale,
          e.ci_rel_hi = t.ci_hi / t.scale;
        n = std::max(n, t.n);
        if (!deciding || t.p > deciding->p) deciding = &t;
      }
      evidence.push_back(e);
    }
    std::string reason;
    const std::string verdict = to_string(claim_verdict(evidence, alpha, min_effect, &reason));
    if (family > 0 && deciding && n < observations_needed(alpha, family, true))
      reason += "; at " + std::to_string(n) +
                " observations no one-sided signed-rank test can reach p_holm <= 0.05 over the "
                "study's " +
                std::to_string(family) + " tested claims: that needs n >= " +
                std::to_string(observations_needed(alpha, family, true));
    const double effect = deciding ? deciding->effect : NAN;
    const double scale = deciding ? deciding->scale : NAN;
    const double effect_rel = std::isfinite(scale) && scale > 0 ? effect / scale : NAN;
    const json ci = deciding && std::isfinite(deciding->ci_lo)
                        ? json::array({deciding->ci_lo, deciding->ci_hi})
                        : json();
    claims_json.push_back({{"id", c.id},
                           {"claim", c.claim},
                           {"section", c.section},
                           {"figures", c.figures},
                           {"urtrace", c.urtrace},
                           {"test", c.test},
                           {"n", n},
                           {"p", nullable(p)},
                           {"p_holm", nullable(holm[i].p_holm)},
                           {"effect", nullable(effect)},
                           {"effect_rel", nullable(effect_rel)},
                           {"ci", ci},
                           {"verdict", verdict},
                           {"reason", reason}});
    claims_table.rows.push_back({c.id, c.claim, c.section, c.urtrace, c.test, std::to_string(n),
                                 num(p), num(holm[i].p_holm), num(effect), num(effect_rel),
                                 ci.is_null() ? "" : num(ci[0].get<double>()),
                                 ci.is_null() ? "" : num(ci[1].get<double>()), verdict, reason});
  }
  st.table("claims", "The paper's claims tested",
           "verdict at alpha 0.05, Holm over the claims (each claim an intersection-union test of "
           "its own tests), a difference below the minimal effect of interest equivalent",
           "urtrace paper --out DIR", claims_table);
  return claims_json;
}

}  // namespace paper
}  // namespace urtrace
