// `urtrace paper`: the paper's claims tested over the seeds. Each claim gathers rank tests (a
// one-sided p for the claimed direction and one for the opposite) and deterministic conditions
// from what the tables found (Evidence); Holm's correction runs over each claim's own tests, and
// claim_verdict() reads the verdict off them.

#include <cmath>
#include <cstdio>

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
    case Verdict::Undetermined:
      return "undetermined";
  }
  return "?";
}

Verdict claim_verdict(const std::vector<ClaimEvidence>& evidence, double alpha,
                      std::string* reason) {
  int claimed = 0, reverse = 0;
  std::string detail;
  for (const ClaimEvidence& e : evidence) {
    const bool yes = e.deterministic ? e.satisfied : e.p_holm <= alpha;
    const bool no = e.deterministic ? !e.satisfied : e.p_reverse <= alpha;
    claimed += yes, reverse += no;
    if (!detail.empty()) detail += "; ";
    char buf[256];
    if (e.deterministic)
      std::snprintf(buf, sizeof buf, "%s: %s", e.what.c_str(), e.satisfied ? "yes" : "no");
    else
      std::snprintf(buf, sizeof buf, "%s: p_holm %.3g%s (n %d)", e.what.c_str(), e.p_holm,
                    yes ? ", significant" : (no ? ", the opposite significant" : ""), e.n);
    detail += buf;
  }
  const int n = int(evidence.size());
  if (reason) *reason = detail;
  if (n > 0 && claimed == n) return Verdict::Holds;
  if (claimed == 0 && reverse > 0) return Verdict::DoesNotHold;
  if (claimed > 0) return Verdict::Partly;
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
  double p = 1, p_reverse = 1;
  int n = 0;
  bool deterministic = false, satisfied = false;
};

struct PendingClaim {
  std::string id, claim, section, figures, urtrace, test;
  std::vector<PendingTest> tests;
  json ci = nullptr;
};

PendingTest mwu_less(const std::string& what, const std::vector<double>& a,
                     const std::vector<double>& b) {
  PendingTest t;
  t.what = what;
  t.p = mann_whitney_u(a, b, Alternative::Less).p;
  t.p_reverse = mann_whitney_u(a, b, Alternative::Greater).p;
  t.n = int(std::min(a.size(), b.size()));
  return t;
}

PendingTest wilcoxon_less(const std::string& what, const std::vector<double>& d) {
  PendingTest t;
  t.what = what;
  t.p = wilcoxon_signed_rank(d, Alternative::Less).p;
  t.p_reverse = wilcoxon_signed_rank(d, Alternative::Greater).p;
  t.n = int(d.size());
  return t;
}

PendingTest condition(const std::string& what, bool satisfied) {
  PendingTest t;
  t.what = what;
  t.deterministic = true, t.satisfied = satisfied;
  t.p = satisfied ? 0 : 1, t.p_reverse = satisfied ? 1 : 0;
  return t;
}

json ci_json(const std::vector<double>& x) {
  const MedianInterval m = bootstrap_median_ci(x);
  return json::array({m.lo, m.hi});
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
                         const std::string& f, const char* section) {
  auto& cells = ev.cells;
  const std::vector<std::string>& fitnesses = kFitnesses;
  PendingClaim c;
  c.id = id, c.section = section, c.figures = "table6, fig5";
  c.claim = "DE-" + upper(f) + " gives the least contour error on the " +
            (contour == "linear" ? std::string("linear") : std::string("non-linear (circular)")) +
            " contour";
  c.test = "Mann-Whitney U of ec_mean, one-sided, against each other fitness, Holm over the claim";
  std::string figs;
  for (const std::string& g : fitnesses) {
    figs += (figs.empty() ? "" : ", ") + upper(g) + " " + um(median(cells[contour][g].ec_mean));
    if (g != f)
      c.tests.push_back(mwu_less(upper(f) + " < " + upper(g), cells[contour][f].ec_mean,
                                 cells[contour][g].ec_mean));
  }
  c.urtrace = "median e_c mean: " + figs;
  c.ci = ci_json(cells[contour][f].ec_mean);
  return c;
}

// c3: PDC-PID shows no overshoot
PendingClaim no_overshoot(Evidence& ev) {
  const std::vector<std::string>& contours = kContours;
  auto& hand_overshoot = ev.hand_overshoot;
  auto& tuned_overshoot = ev.tuned_overshoot;
  PendingClaim c;
  c.id = "c3", c.section = "§4", c.figures = "steps, fig9, fig10";
  c.claim = "PDC-PID shows no overshoot in its step response, and none once DE-tuned";
  c.test = "largest overshoot of any joint over configurations 1-2 (and seeds) <= 0.1 %";
  c.tests.push_back(
      condition("hand-gain PDC " + fmt("%.3g", hand_overshoot) + " %", hand_overshoot <= 0.1));
  for (int k = 0; k < 2; ++k)
    c.tests.push_back(
        condition("DE-tuned (" + contours[k] + ") PDC " + fmt("%.3g", tuned_overshoot[k]) + " %",
                  tuned_overshoot[k] <= 0.1));
  c.urtrace = "largest PDC overshoot: hand " + fmt("%.3g", hand_overshoot) +
              " %, DE-tuned linear " + fmt("%.3g", tuned_overshoot[0]) + " %, circular " +
              fmt("%.3g", tuned_overshoot[1]) + " % (TDC in the steps table)";
  return c;
}

// c4: the smallest contour error comes with the smallest torque
PendingClaim least_error_least_torque(Evidence& ev) {
  const std::vector<std::string>& contours = kContours;
  const std::vector<std::string>& fitnesses = kFitnesses;
  auto& cells = ev.cells;
  PendingClaim c;
  c.id = "c4", c.section = "§4", c.figures = "table6, fig8";
  c.claim = "the smallest contour error comes with the smallest torque";
  c.test =
      "per contour, Mann-Whitney U of the summed mean |tau| of the fitness with the "
      "smallest median e_c against each other fitness, one-sided, Holm over the claim";
  for (const std::string& contour : contours) {
    std::string best = fitnesses[0];
    for (const std::string& f : fitnesses)
      if (median(cells[contour][f].ec_mean) < median(cells[contour][best].ec_mean)) best = f;
    std::string figs;
    for (const std::string& f : fitnesses) {
      figs += (figs.empty() ? "" : ", ") + upper(f) + " " +
              fmt("%.4g", median(cells[contour][f].tau_sum)) + " N m";
      if (f != best)
        c.tests.push_back(mwu_less(contour + ": torque " + upper(best) + " < " + upper(f),
                                   cells[contour][best].tau_sum, cells[contour][f].tau_sum));
    }
    c.urtrace += (c.urtrace.empty() ? "" : "; ") + contour + ": least e_c " + upper(best) +
                 ", summed mean |tau| " + figs;
    if (contour == "linear") c.ci = ci_json(cells[contour][best].tau_sum);
  }
  return c;
}

// c5: DE beats traditional tuning
PendingClaim beats_traditional(Evidence& ev) {
  const std::vector<std::string>& contours = kContours;
  auto& cells = ev.cells;
  auto& zn_iae = ev.zn_iae;
  auto& hand_iae = ev.hand_iae;
  PendingClaim c;
  c.id = "c5", c.section = "§1, §5", c.figures = "compare_traditional";
  c.claim = "DE beats traditional tuning (especially on the non-linear contour)";
  c.test = "Wilcoxon signed-rank of DE's IAE minus the method's, one-sided, Holm over the claim";
  for (const std::string& contour : contours) {
    for (const auto& [name, value] : std::vector<std::pair<std::string, double>>{
             {"Ziegler-Nichols", zn_iae[contour]}, {"hand gains", hand_iae[contour]}}) {
      std::vector<double> d;
      for (double v : cells[contour]["iae"].iae) d.push_back(v - value);
      c.tests.push_back(wilcoxon_less(contour + ": DE < " + name, d));
    }
    c.urtrace += (c.urtrace.empty() ? "" : "; ") + contour + " IAE: DE median " +
                 fmt("%.3g", median(cells[contour]["iae"].iae)) + ", ZN " +
                 fmt("%.3g", zn_iae[contour]) + ", hand " + fmt("%.3g", hand_iae[contour]) + " m s";
  }
  c.ci = ci_json(cells["linear"]["iae"].iae);
  return c;
}

// c6: DE > PSO > GA
PendingClaim de_pso_ga(Evidence& ev) {
  auto& by_tuner = ev.by_tuner;
  PendingClaim c;
  c.id = "c6", c.section = "§1 (ref. [8])", c.figures = "compare_tuners, fig_tuners";
  c.claim = "DE > PSO > GA";
  c.test = "Mann-Whitney U of the best IAE, one-sided, Holm over the claim";
  c.tests.push_back(mwu_less("DE < PSO", by_tuner["de"], by_tuner["pagmo-pso"]));
  c.tests.push_back(mwu_less("PSO < GA", by_tuner["pagmo-pso"], by_tuner["pagmo-sga"]));
  for (const std::string& a : paper_compared_tuners())
    c.urtrace += (c.urtrace.empty() ? "median best IAE: " : ", ") + a + " " +
                 fmt("%.3g", median(by_tuner[a]));
  c.ci = ci_json(by_tuner["de"]);
  return c;
}

// c7: the DE-tuned APF gives the smoothest collision-free path
PendingClaim smoothest_path(Evidence& ev) {
  auto& energy_diff = ev.energy_diff;
  auto& de_scenes_ok = ev.de_scenes_ok;
  PendingClaim c;
  c.id = "c7", c.section = "§2.2, §5", c.figures = "apf_scenes, fig12";
  c.claim = "the DE-tuned APF gives the smoothest collision-free path";
  c.test =
      "Wilcoxon signed-rank over random scenes of the bending energy (DE minus Table 7; "
      "a path that collides or stops short counts as infinitely rough), one-sided; "
      "and every DE path collision-free";
  c.tests.push_back(wilcoxon_less("DE smoother than Table 7", energy_diff));
  c.tests.push_back(condition("every DE-tuned path reaches its goal collision-free", de_scenes_ok));
  std::vector<double> finite;
  for (double v : energy_diff)
    if (std::isfinite(v)) finite.push_back(v);
  c.urtrace = "bending energy DE - Table 7 over " + std::to_string(energy_diff.size()) +
              " scenes: median " +
              (finite.empty() ? std::string("n/a") : fmt("%.3g", median(energy_diff))) + " rad^2/m";
  if (!finite.empty() && finite.size() == energy_diff.size()) c.ci = ci_json(energy_diff);
  return c;
}

// c8: DE tuning of the APF is cheap
PendingClaim cheap_apf_tuning(Study& st) {
  const int S = st.seeds;
  const PaperBudget& b = st.budget;
  PendingClaim c;
  c.id = "c8", c.section = "§2.2, §5", c.figures = "table7, fig11";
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
  c.ci = ci_json(apf);
  return c;
}

// c9: PDC-APF follows the contour more closely than the APF alone
PendingClaim pdc_apf_closer(Evidence& ev) {
  auto& pdcapf_arc_mean = ev.pdcapf_arc_mean;
  auto& pdcapf_clearance = ev.pdcapf_clearance;
  auto& apf_arc_mean = ev.apf_arc_mean;
  auto& ignore_clearance = ev.ignore_clearance;
  PendingClaim c;
  c.id = "c9", c.section = "§4 (Figs. 14-15)", c.figures = "fig14_15_cases, fig14, fig15";
  c.claim =
      "PDC-APF follows the contour more closely than the APF alone while avoiding the "
      "obstacle";
  c.test =
      "Wilcoxon signed-rank over seeds of PDC-APF's mean deviation over the arc minus the "
      "APF's, one-sided; and the whole arm clear of the sphere in every seed";
  std::vector<double> d;
  for (double v : pdcapf_arc_mean) d.push_back(v - apf_arc_mean);
  c.tests.push_back(wilcoxon_less("PDC-APF closer than the APF alone", d));
  const double cmin = *std::min_element(pdcapf_clearance.begin(), pdcapf_clearance.end());
  const long clear = std::count_if(pdcapf_clearance.begin(), pdcapf_clearance.end(),
                                   [](double v) { return v > 0; });
  c.tests.push_back(condition("PDC-APF's whole arm clear of the sphere in " +
                                  std::to_string(clear) + " of " +
                                  std::to_string(pdcapf_clearance.size()) + " seeds (min " +
                                  fmt("%.3g", cmin * 1e3) + " mm)",
                              clear == long(pdcapf_clearance.size())));
  c.urtrace = "mean deviation over 0-135 deg: PDC-APF median " +
              fmt("%.3g", median(pdcapf_arc_mean) * 1e3) + " mm, APF alone " +
              fmt("%.3g", apf_arc_mean * 1e3) + " mm; whole-arm clearance PDC-APF min " +
              fmt("%.3g", cmin * 1e3) + " mm, PDC ignoring the sphere " +
              fmt("%.3g", ignore_clearance * 1e3) + " mm";
  c.ci = ci_json(pdcapf_arc_mean);
  return c;
}

}  // namespace

json write_claims(Study& st, Evidence& ev, double alpha) {
  std::vector<PendingClaim> claims;
  claims.push_back(least_error(ev, "c1", "linear", "ise", "§4-5"));
  claims.push_back(least_error(ev, "c2", "circular", "iae", "§4-5"));
  claims.push_back(no_overshoot(ev));
  claims.push_back(least_error_least_torque(ev));
  claims.push_back(beats_traditional(ev));
  claims.push_back(de_pso_ga(ev));
  claims.push_back(smoothest_path(ev));
  claims.push_back(cheap_apf_tuning(st));
  claims.push_back(pdc_apf_closer(ev));
  // Holm over each claim's own tests (the claim is the family), each direction its own family
  json claims_json = json::array();
  Table claims_table;
  claims_table.header = {"id", "claim",  "section", "urtrace", "test",    "n",
                         "p",  "p_holm", "ci_lo",   "ci_hi",   "verdict", "reason"};
  for (const PendingClaim& c : claims) {
    std::vector<double> raw, raw_reverse;
    for (const PendingTest& t : c.tests)
      if (!t.deterministic) raw.push_back(t.p), raw_reverse.push_back(t.p_reverse);
    const std::vector<double> adj = holm(raw), adj_reverse = holm(raw_reverse);
    const int family = int(raw.size());
    std::vector<ClaimEvidence> evidence;
    double p = NAN, p_holm = NAN;
    int n = 0;
    std::size_t k = 0;
    for (const PendingTest& t : c.tests) {
      ClaimEvidence e;
      e.what = t.what, e.n = t.n;
      if (t.deterministic) {
        e.deterministic = true, e.satisfied = t.satisfied;
      } else {
        e.p_holm = adj[k], e.p_reverse = adj_reverse[k];
        p = std::isnan(p) ? raw[k] : std::max(p, raw[k]);
        p_holm = std::isnan(p_holm) ? adj[k] : std::max(p_holm, adj[k]);
        n = std::max(n, t.n);
        ++k;
      }
      evidence.push_back(e);
    }
    std::string reason;
    const std::string verdict = to_string(claim_verdict(evidence, alpha, &reason));
    const bool wilcoxon = c.test.rfind("Wilcoxon", 0) == 0;
    if (family > 0 && n < observations_needed(alpha, family, wilcoxon))
      reason +=
          "; at " + std::to_string(n) + " observations no one-sided test can reach p_holm " +
          "<= 0.05 over the claim's " + std::to_string(family) + " test" + (family > 1 ? "s" : "") +
          ": that needs n >= " + std::to_string(observations_needed(alpha, family, wilcoxon)) +
          (wilcoxon ? "" : " per group");
    const json ci = c.ci;
    claims_json.push_back({{"id", c.id},
                           {"claim", c.claim},
                           {"section", c.section},
                           {"figures", c.figures},
                           {"urtrace", c.urtrace},
                           {"test", c.test},
                           {"n", n},
                           {"p", std::isnan(p) ? json() : json(p)},
                           {"p_holm", std::isnan(p_holm) ? json() : json(p_holm)},
                           {"ci", ci},
                           {"verdict", verdict},
                           {"reason", reason}});
    claims_table.rows.push_back({c.id, c.claim, c.section, c.urtrace, c.test, std::to_string(n),
                                 num(p), num(p_holm), ci.is_null() ? "" : num(ci[0].get<double>()),
                                 ci.is_null() ? "" : num(ci[1].get<double>()), verdict, reason});
  }
  st.table("claims", "The paper's claims tested",
           "verdict at alpha 0.05 after Holm's correction over each claim's own tests",
           "urtrace paper --out DIR", claims_table);
  return claims_json;
}

}  // namespace paper
}  // namespace urtrace
