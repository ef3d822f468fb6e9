// `urtrace paper` as a library call at tiny budgets (so it also runs under the sanitizers): the
// tables equal the parts they come from, a resume skips the finished parts and gives the same
// tables; the claims' verdict logic on constructed evidence.

#include "urtrace/paper/study.hpp"

#include <filesystem>
#include <map>

#include <gtest/gtest.h>

#include "../support.hpp"
#include "paper_checks.hpp"
#include "urtrace/error.hpp"
#include "urtrace/metrics/statistics.hpp"
#include "urtrace/tune/algorithm.hpp"

namespace urtrace {
namespace {

namespace fs = std::filesystem;

PaperRequest tiny(const fs::path& out) {
  PaperRequest r;
  r.out = out;
  r.seeds = 1;
  PaperBudget b;
  b.np = 4, b.generations = 1, b.apf_np = 4, b.apf_generations = 1;
  b.random_scenes = 2, b.step_duration_s = 0.5;
  b.step_targets = 1, b.obstacle_placements = 2;
  r.budget_override = b;
  return r;
}

TEST(PaperStudy, TablesEqualTheirPartsAndResumeSkipsFinishedParts) {
  const fs::path dir = testing::fresh_dir("paper_tiny");
  const PaperResult first = run_paper_study(tiny(dir));
  ASSERT_FALSE(first.interrupted);
  EXPECT_EQ(first.parts_run, first.parts_total);
  EXPECT_EQ(first.parts_skipped, 0);
  EXPECT_GT(testing::check_tables_against_parts(dir), 100);
  EXPECT_GT(testing::check_figures_against_parts(dir), 100);
  EXPECT_EQ(first.study["claims"].size(), 10u);
  EXPECT_GT(first.study["timing"]["floor_s"].get<double>(), 0);
  EXPECT_GT(first.study["timing"]["rollout_steps"].get<long long>(), 0);

  // a second run into the same directory is refused unless resuming
  try {
    run_paper_study(tiny(dir));
    FAIL() << "a second fresh run was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.field(), "out");
    EXPECT_NE(std::string(e.what()).find("--resume"), std::string::npos) << e.what();
  }

  // a copy with two parts unfinished and no tables: resume runs exactly those two
  const fs::path copy = testing::fresh_dir("paper_tiny_resumed");
  fs::copy(dir, copy, fs::copy_options::recursive);
  fs::remove(copy / "study.json");
  fs::remove_all(copy / "tables");
  fs::remove_all(copy / "figures");
  fs::remove(copy / "parts" / "track-linear-hand" / "part.json");
  fs::remove(copy / "parts" / "apf-scene1-de" / "part.json");
  fs::remove(copy / "parts" / "apf-scene1-de" / "checkpoint.json");
  PaperRequest again = tiny(copy);
  again.resume = true;
  const PaperResult second = run_paper_study(again);
  EXPECT_EQ(second.parts_run, 2);
  EXPECT_EQ(second.parts_skipped, first.parts_total - 2);
  testing::expect_same_tables(dir, copy);
  EXPECT_EQ(testing::file_text(dir / "figures" / "fig3.csv"),
            testing::file_text(copy / "figures" / "fig3.csv"));
}

TEST(PaperStudy, AnInterruptedPartCountsEveryAttempt) {
  // stopped as soon as a tuning part has checkpointed a generation: that part is cut mid-way
  const fs::path dir = testing::fresh_dir("paper_cut");
  PaperRequest r = tiny(dir);
  std::atomic<bool> stop{false};
  r.stop = &stop;
  r.on_progress = [&](const std::string& part, double, double) {
    if (fs::exists(dir / "parts" / part / "checkpoint.json")) stop = true;
  };
  ASSERT_TRUE(run_paper_study(r).interrupted);
  std::map<std::string, nlohmann::json> cut;
  for (const auto& e : fs::directory_iterator(dir / "parts"))
    if (fs::exists(e.path() / "part-progress.json"))
      cut[e.path().filename().string()] = testing::read_json(e.path() / "part-progress.json");
  ASSERT_FALSE(cut.empty());
  PaperRequest again = tiny(dir);
  again.resume = true;
  ASSERT_FALSE(run_paper_study(again).interrupted);
  for (const auto& [name, first] : cut) {
    SCOPED_TRACE(name);
    EXPECT_EQ(first["attempts"], 1);
    const auto part = testing::read_json(dir / "parts" / name / "part.json");
    EXPECT_EQ(part["attempts"], 2);
    EXPECT_GE(part["rollout_steps"].get<long long>(), first["rollout_steps"].get<long long>());
    EXPECT_GE(part["seconds"].get<double>(), first["seconds"].get<double>());
    EXPECT_FALSE(fs::exists(dir / "parts" / name / "part-progress.json"));
  }
}

TEST(PaperStudy, StopBeforeStartRunsNothingAndWritesNoStudy) {
  const fs::path dir = testing::fresh_dir("paper_stopped");
  PaperRequest r = tiny(dir);
  std::atomic<bool> stop{true};
  r.stop = &stop;
  const PaperResult out = run_paper_study(r);
  EXPECT_TRUE(out.interrupted);
  EXPECT_EQ(out.parts_run, 0);
  EXPECT_FALSE(fs::exists(dir / "study.json"));
}

TEST(PaperStudy, RefusesBadSettings) {
  PaperRequest r = tiny(testing::fresh_dir("paper_bad"));
  r.seeds = 0;
  try {
    run_paper_study(r);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.field(), "seeds");
    EXPECT_NE(std::string(e.what()).find("got 0"), std::string::npos) << e.what();
  }
}

TEST(PaperStudy, ComparedTunersStartWithThePapersDe) {
  ASSERT_FALSE(paper_compared_tuners().empty());
  EXPECT_EQ(paper_compared_tuners().front(), "de");
  for (const std::string& a : paper_compared_tuners())
    EXPECT_NO_THROW(tune::parse_algorithm(a)) << a;
}

// a test's evidence: its corrected p both ways and its relative effect with its interval
ClaimEvidence test_evidence(const std::string& what, double p, double p_reverse,
                            double effect = -0.2, double lo = -0.3, double hi = -0.1) {
  ClaimEvidence e;
  e.what = what, e.p_holm = p, e.p_reverse = p_reverse, e.n = 5;
  e.effect_rel = effect, e.ci_rel_lo = lo, e.ci_rel_hi = hi;
  return e;
}

ClaimEvidence condition(const std::string& what, bool met) {
  ClaimEvidence e;
  e.what = what, e.deterministic = true, e.satisfied = met;
  return e;
}

constexpr double kAlpha = 0.05, kMinEffect = 0.05;

Verdict verdict_of(const std::vector<ClaimEvidence>& evidence, std::string* reason = nullptr) {
  return claim_verdict(evidence, kAlpha, kMinEffect, reason);
}

TEST(ClaimVerdict, EveryOutcomeOnConstructedEvidence) {
  std::string reason;
  EXPECT_EQ(verdict_of({test_evidence("a", 0.01, 1), test_evidence("b", 0.04, 1)}, &reason),
            Verdict::Holds);
  EXPECT_NE(reason.find("a: p_holm 0.01, effect -20 % [-30, -10] (n 5): supports"),
            std::string::npos)
      << reason;
  EXPECT_EQ(verdict_of({test_evidence("a", 0.01, 1), test_evidence("b", 0.2, 0.7)}),
            Verdict::Partly);
  EXPECT_EQ(verdict_of({test_evidence("a", 0.3, 0.6), test_evidence("b", 0.07, 0.9)}),
            Verdict::Undetermined);
  EXPECT_EQ(verdict_of({}), Verdict::Undetermined);
  // conditions alone: every one met holds, one unmet does not hold
  EXPECT_EQ(verdict_of({condition("no overshoot", true)}), Verdict::Holds);
  EXPECT_EQ(verdict_of({condition("no overshoot", true), condition("tuned", false)}, &reason),
            Verdict::DoesNotHold);
  EXPECT_EQ(reason, "no overshoot: yes; tuned: no");
}

// an ordering claim one of whose components is significantly reversed does not hold, however
// the others go (DE better than PSO and GA, with DE losing to PSO in every seed)
TEST(ClaimVerdict, AReversedComponentMakesTheClaimNotHold) {
  std::string reason;
  EXPECT_EQ(verdict_of({test_evidence("PSO < GA", 0.01, 1),
                        test_evidence("DE < PSO", 0.99, 0.03, 0.4, 0.2, 0.6)},
                       &reason),
            Verdict::DoesNotHold);
  EXPECT_NE(reason.find("DE < PSO: p_holm 0.99, effect +40 % [+20, +60] (n 5): contradicts"),
            std::string::npos)
      << reason;
  // the mirror: the claim worded the other way round holds on the same data
  EXPECT_EQ(verdict_of({test_evidence("GA > PSO", 0.01, 1), test_evidence("PSO < DE", 0.03, 0.99)}),
            Verdict::Holds);
}

// a met side condition does not decide an undecided test
TEST(ClaimVerdict, AMetSideConditionDecidesNothingByItself) {
  EXPECT_EQ(
      verdict_of({condition("clear of the obstacle", true), test_evidence("closer", 0.5, 0.5)}),
      Verdict::Undetermined);
  EXPECT_EQ(
      verdict_of({condition("clear of the obstacle", true), test_evidence("closer", 0.01, 1)}),
      Verdict::Holds);
}

// a difference below the minimal effect is equivalent: significant but small, or undecided with
// its whole interval inside +-5 %; an undecided test with a wide interval stays undetermined
TEST(ClaimVerdict, ADifferenceBelowTheMinimalEffectIsEquivalent) {
  std::string reason;
  EXPECT_EQ(verdict_of({test_evidence("IAE < MSDAE", 0.01, 1, -0.006, -0.01, -0.002)}, &reason),
            Verdict::Equivalent);
  EXPECT_NE(reason.find("below the minimal effect"), std::string::npos) << reason;
  EXPECT_EQ(verdict_of({test_evidence("tau", 0.4, 0.4, 0.00003, -0.0001, 0.0002)}),
            Verdict::Equivalent);
  EXPECT_EQ(verdict_of({test_evidence("tau", 0.4, 0.4, -0.01, -0.2, 0.1)}), Verdict::Undetermined);
  // one component equivalent, one supporting: partly; a reversed but small one contradicts nothing
  EXPECT_EQ(verdict_of({test_evidence("a", 0.01, 1), test_evidence("b", 0.01, 1, -0.01, -0.02, 0)}),
            Verdict::Partly);
  EXPECT_EQ(verdict_of({test_evidence("a", 0.9, 0.01, 0.01, 0.005, 0.02)}), Verdict::Equivalent);
  // the boundary: exactly 5 % is an effect of interest
  EXPECT_EQ(verdict_of({test_evidence("a", 0.01, 1, -0.05, -0.06, -0.04)}), Verdict::Holds);
  // no scale (NaN effect): no equivalence is judged
  EXPECT_EQ(verdict_of({test_evidence("energy", 0.01, 1, NAN, NAN, NAN)}), Verdict::Holds);
}

// seeds that share their draws are tested paired: a method better in every one of 8 seeds is
// significant after Holm's first step over 8 tested claims (2^-8 x 8 = 0.031), at 5
// seeds it cannot be (2^-5 x 8 = 0.25), whatever the effect
TEST(ClaimVerdict, PairedSeedsAgainstHolmOverTheClaims) {
  // differences -0.1 ... -0.8: no ties, so the exact null distribution applies
  const std::vector<double> better{1.0, 1.3, 0.9, 1.1, 1.2, 1.0, 1.4, 0.8},
      worse{1.1, 1.5, 1.2, 1.5, 1.7, 1.6, 2.1, 1.6};
  std::vector<double> d;
  for (std::size_t i = 0; i < better.size(); ++i) d.push_back(better[i] - worse[i]);
  const double p8 = wilcoxon_signed_rank(d, Alternative::Less).p;
  EXPECT_NEAR(p8, 1.0 / 256, 1e-15);
  EXPECT_EQ(verdict_of({test_evidence("8 seeds", 8 * p8, 1)}), Verdict::Holds);
  const std::vector<double> d5(d.begin(), d.begin() + 5);
  const double p5 = wilcoxon_signed_rank(d5, Alternative::Less).p;
  EXPECT_NEAR(p5, 1.0 / 32, 1e-15);
  EXPECT_EQ(verdict_of({test_evidence("5 seeds", 8 * p5, 1)}), Verdict::Undetermined);
  EXPECT_EQ(observations_needed(kAlpha, 8, true), 8);
}

TEST(ClaimVerdict, ObservationsNeededMatchTheExactMinima) {
  // Wilcoxon, one test: 2^-5 = 0.031 <= 0.05 < 2^-4
  EXPECT_EQ(observations_needed(0.05, 1, true), 5);
  // Mann-Whitney, one test: 1 / C(6, 3) = 0.05
  EXPECT_EQ(observations_needed(0.05, 1, false), 3);
  // over 16 tests: 2^-9 <= 0.003125 < 2^-8; 1 / C(12, 6) = 0.00108 <= 0.003125 < 1 / C(10, 5)
  EXPECT_EQ(observations_needed(0.05, 16, true), 9);
  EXPECT_EQ(observations_needed(0.05, 16, false), 6);
  // and the minima really are what the tests give
  EXPECT_NEAR(wilcoxon_signed_rank({-1, -2, -3, -4, -5}, Alternative::Less).p, 1.0 / 32, 1e-15);
  EXPECT_NEAR(mann_whitney_u({1, 2, 3}, {4, 5, 6}, Alternative::Less).p, 1.0 / 20, 1e-15);
}

}  // namespace
}  // namespace urtrace
