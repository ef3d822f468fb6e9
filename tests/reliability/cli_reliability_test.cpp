// Issue 13's cases, one regression test each: inputs that once gave a silently wrong result, a
// crash or a hang, or wrote where they should not. Every refusal exits with its documented code,
// in one line naming the field and the value, and leaves --out as it was.

#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include "support.hpp"
#include "urtrace/scenario/scenario.hpp"

namespace urtrace {
namespace {

namespace fs = std::filesystem;
using testing::directory_state;
using testing::edit_scenario;
using testing::fresh_dir;
using testing::read_json;
using testing::run_cli;

struct Edit {
  const char* table;
  const char* key;
  const char* value;
};

struct Case {
  const char* name;
  const char* base;  // a built-in scenario, edited; "" for no scenario file
  std::vector<Edit> edits;
  const char* command;  // {scenario} and {out} are replaced
  int exit_code;
  const char* message;  // part of the one line printed
};

std::string replace_all(std::string s, const std::string& what, const std::string& with) {
  for (std::size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + with.size()))
    s.replace(at, what.size(), with);
  return s;
}

void PrintTo(const Case& c, std::ostream* os) {
  *os << c.name;
}

class Refused : public ::testing::TestWithParam<Case> {};

TEST_P(Refused, WithItsExitCodeInOneLineNamingTheFieldAndWritingNothing) {
  const Case& c = GetParam();
  std::string scenario;
  if (*c.base) {
    std::string text = builtin_scenario_text(c.base);
    for (const Edit& e : c.edits) text = edit_scenario(text, e.table, e.key, e.value);
    scenario = testing::write_temp(std::string(c.name) + ".toml", text).string();
  }
  const fs::path out = fresh_dir(std::string("refused_") + c.name);
  const std::string args =
      replace_all(replace_all(c.command, "{scenario}", scenario), "{out}", out.string());
  const auto r = run_cli(args);
  EXPECT_EQ(r.exit_code, c.exit_code) << args << "\n" << r.out;
  EXPECT_NE(r.out.find(c.message), std::string::npos) << args << "\n" << r.out;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  EXPECT_EQ(r.out.rfind("urtrace: ", 0), 0u) << r.out;
  EXPECT_FALSE(fs::exists(out)) << "a refused run created " << out;
}

const std::vector<Case> kCases = {
    // the sample count once wrapped to one sample: completed, IAE 0
    {"duration_wraps",
     "paper-linear",
     {{"contour", "duration_s", "4294967.296"}},
     "track {scenario} --out {out}",
     2,
     ":15: [contour].duration_s: 4.29497e+06 s"},
    {"duration_2_53",
     "paper-linear",
     {{"contour", "duration_s", "9007199254740993"}},
     "track {scenario} --out {out}",
     2,
     "[contour].duration_s: 9.0072e+15 s"},
    {"duration_below_one_period",
     "paper-linear",
     {{"contour", "duration_s", "1e-320"}},
     "track {scenario} --out {out}",
     2,
     "[contour].duration_s: 9.99989e-321 s is shorter than one control period (0.001 s)"},
    {"rate_tiny",
     "paper-linear",
     {{"sim", "rate_hz", "0.001"}},
     "tune {scenario} --out {out}",
     2,
     "[sim].rate_hz must lie in [10, 1000000] Hz, got 0.001"},
    {"settle_huge",
     "paper-linear",
     {{"sim", "settle_s", "1e308"}},
     "track {scenario} --out {out}",
     2,
     "[sim].settle_s must lie in [0, 86400] s, got 1e+308"},
    // an integer literal beyond 2^53 in a float field once ended in "bad optional access"
    {"integer_beyond_2_53",
     "paper-linear",
     {{"sim", "settle_s", "9007199254740993"}},
     "track {scenario} --out {out}",
     2,
     "[sim].settle_s must lie in [0, 86400] s, got 9.0072e+15"},
    // NaN through IK: huge rotation vectors and radii
    {"rotvec_huge",
     "paper-linear",
     {{"tool", "rpy_rad", ""}, {"tool", "rotvec_rad", "[1e200, 0, 0]"}},
     "track {scenario} --controller tdc --out {out}",
     2,
     "[tool].rotvec_rad = 1e+200 rad lies beyond ±1e+06 rad"},
    {"radius_huge",
     "paper-circular",
     {{"contour", "radius_m", "1e308"}},
     "track {scenario} --controller tdc --out {out}",
     2,
     "[contour].radius_m = 1e+308 m lies beyond ±1000 m"},
    {"normal_huge",
     "paper-circular",
     {{"contour", "normal", "[1e308, 0, 1]"}},
     "track {scenario} --out {out}",
     2,
     "[contour].normal must be non-zero with components within"},
    {"point_huge",
     "paper-linear",
     {{"contour", "from_m", "[1e300, 0, 0.3]"}},
     "track {scenario} --out {out}",
     2,
     "[contour].from_m = 1e+300 m lies beyond ±1000 m"},
    // integers beyond their type once became 0 (or crashed, or hung)
    {"max_iterations_2_31",
     "paper-apf",
     {{"plan", "max_iterations", "2147483648"}},
     "plan {scenario} --out {out}",
     2,
     "[plan].max_iterations must be a whole number in [1, 100000000], got 2147483648"},
    {"contour_samples_beyond_int",
     "paper-pdc-apf",
     {{"plan", "contour_samples", "3000000000"}},
     "plan {scenario} --out {out}",
     2,
     "[plan].contour_samples must be a whole number in [1, 1000000], got 3000000000"},
    {"escapes_beyond_int",
     "paper-apf",
     {{"plan", "escapes", "2147483648"}},
     "plan {scenario} --out {out}",
     2,
     "[plan].escapes must be a whole number in [0, 10000]"},
    {"grid_points_beyond_int",
     "paper-apf",
     {{"plan", "grid_points", "2147483648"}},
     "plan {scenario} --out {out}",
     2,
     "[plan].grid_points must be a whole number in [2, 2000]"},
    {"plan_seed_beyond_2_53",
     "paper-apf",
     {{"plan", "seed", "9007199254740993"}},
     "plan {scenario} --out {out}",
     2,
     "[plan].seed must be a whole number in [0, 9007199254740992]"},
    // k_a = 0 in contour mode once hung (the step halving never ended); now named by file:line
    {"contour_k_a_zero",
     "paper-pdc-apf",
     {{"plan", "k_a", "0"}},
     "plan {scenario} --out {out}",
     2,
     ": [plan].k_a: contour field: k_a must be positive and finite, got 0"},
    // a scene without obstacles once wrote min_clearance_m: null
    {"plan_without_obstacles",
     "paper-apf",
     {{"[[obstacles]]", "", ""}},
     "plan {scenario} --out {out}",
     2,
     "[plan] needs at least one [[obstacles]] entry"},
    {"plan_without_goal",
     "paper-apf",
     {{"plan", "goal_m", ""}},
     "plan {scenario} --out {out}",
     2,
     ":14: [plan].goal_m: point mode needs a goal"},
    {"plan_without_goal_by_flag",
     "paper-apf",
     {{"plan", "goal_m", ""}},
     "plan {scenario} --mode whole-arm --out {out}",
     2,
     ":14: [plan].goal_m: whole-arm mode needs a goal"},
    // non-finite and huge numbers on the command line
    {"ik_rotvec_huge",
     "",
     {},
     "ik --pose 0.45,0,0.3,1e200,0,0",
     2,
     "--pose: value 4 = 1e+200 rad lies beyond ±1e+06 rad"},
    {"ik_seed_huge",
     "",
     {},
     "ik --pose 0.45,0,0.3,3.14159,0,0 --seed 1e300,0,0,0,0,0",
     2,
     "--seed: q1 = 1e+300 rad lies beyond ±1e+06 rad"},
    {"step_duration_inf",
     "",
     {},
     "step --duration-s inf --out {out}",
     2,
     "--duration-s must be positive and finite, got inf"},
    {"step_duration_nan",
     "",
     {},
     "step --duration-s nan --out {out}",
     2,
     "--duration-s must be positive and finite, got nan"},
    {"step_duration_huge",
     "",
     {},
     "step --duration-s 1e308 --out {out}",
     2,
     "--duration-s: 1e+308 s at 1000 Hz is more than 600000 samples"},
    {"threads_huge",
     "",
     {},
     "tune paper-linear --threads 100000 --out {out}",
     2,
     "--threads must lie in [1, 1024], got 100000"},
    {"params_twice",
     "",
     {},
     "tune paper-linear --params kp,kp --out {out}",
     2,
     "--params: kp is named twice"},
    {"unknown_command",
     "",
     {},
     "frobnicate --out {out}",
     2,
     "unknown command 'frobnicate' (known: fk, ik,"},
    // step once suggested a --gains option it does not have
    // an unwritable --out once exited 1 without naming --out
    {"unwritable_out",
     "",
     {},
     "track paper-linear --out /proc/self/urtrace-out",
     2,
     "--out: cannot create directory '/proc/self/urtrace-out'"},
};

INSTANTIATE_TEST_SUITE_P(Issue13, Refused, ::testing::ValuesIn(kCases),
                         [](const ::testing::TestParamInfo<Case>& i) { return i.param.name; });

std::string scenario_file(const std::string& name, const std::string& text) {
  return testing::write_temp(name, text).string();
}

TEST(Issue13, StepWithoutGainsTablesDoesNotSuggestAFlagItLacks) {
  std::string text = builtin_scenario_text("paper-linear");
  text = text.substr(0, text.find("[gains.pdc]")) + text.substr(text.find("[tune]"));
  const auto r = run_cli("step --scenario " + scenario_file("nogains.toml", text) + " --out " +
                         fresh_dir("step_nogains").string());
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("has no [gains.pdc] table: add one to the scenario"), std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find("--gains"), std::string::npos) << r.out;
}

TEST(Issue13, AGainsFileForTheOtherControllerIsRefused) {
  const std::string g = scenario_file(
      "tdc_gains.toml",
      "controller = \"tdc\"\nkp = [1, 1, 1, 1, 1, 1]\nkd = [0, 0, 0, 0, 0, 0]\nki = [0, 0, 0, "
      "0, 0, 0]\n");
  const fs::path out = fresh_dir("gains_other");
  const auto r =
      run_cli("track paper-linear --controller pdc --gains " + g + " --out " + out.string());
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("tdc_gains.toml:1: controller: the gains are for tdc, the run uses pdc"),
            std::string::npos)
      << r.out;
  EXPECT_FALSE(fs::exists(out));
  // the same file under the controller it names runs
  EXPECT_EQ(run_cli("track paper-linear --controller tdc --gains " + g + " --out " + out.string())
                .exit_code,
            0);
}

TEST(Issue13, UserStringsAreEscapedInMessagesAndResultLines) {
  std::string text = builtin_scenario_text("paper-linear");
  text.replace(text.find("name = \"paper-linear\""), std::string("name = \"paper-linear\"").size(),
               "name = \"evil\\u001b[31mred\\nline\"");
  const std::string file = scenario_file("evil.toml", text);
  const auto r = run_cli("plan " + file + " --out " + fresh_dir("evil").string());
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("scenario 'evil\\x1b[31mred\\nline' has no [plan] table"), std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find('\x1b'), std::string::npos);
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  const auto ok = run_cli("track " + file + " --out " + fresh_dir("evil_ok").string());
  EXPECT_EQ(ok.exit_code, 0) << ok.out;
  EXPECT_NE(ok.out.find("evil\\x1b[31mred\\nline pdc: completed"), std::string::npos) << ok.out;
  EXPECT_EQ(ok.out.find('\x1b'), std::string::npos);
}

TEST(Issue22, AGcodeFileNamedWithControlCharactersIsNamedEscaped) {
  // the program's file name carries a newline, a quote and an escape; its error names it, its
  // line and column, on one line with every control character escaped
  const std::string name = "part\n\"x\x1b.nc";
  testing::write_temp(name, "G0 X0 Y0\nG41 G1 X2 F100\n");
  const std::string scene = scenario_file(
      "gcode_evil.toml",
      "[contour]\ntype = \"gcode\"\nfile = \"part\\n\\\"x\\u001b.nc\"\nduration_s = 2\n");
  const auto r = run_cli("track " + scene + " --out " + fresh_dir("gcode_evil").string());
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("part\\n\"x\\x1b.nc:2:1: G41 (cutter radius compensation)"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find('\x1b'), std::string::npos);
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  // a control character inside the program is shown escaped too
  testing::write_temp("ctl.nc", "G1 X1 F100 \x1b\n");
  const std::string ctl = scenario_file(
      "gcode_ctl.toml", "[contour]\ntype = \"gcode\"\nfile = \"ctl.nc\"\nduration_s = 2\n");
  const auto c = run_cli("track " + ctl + " --out " + fresh_dir("gcode_ctl").string());
  EXPECT_EQ(c.exit_code, 2) << c.out;
  EXPECT_NE(c.out.find("ctl.nc:1:12: unexpected character '\\x1b'"), std::string::npos) << c.out;
  EXPECT_EQ(c.out.find('\x1b'), std::string::npos);
}

TEST(Issue13, DenormalsAreFiniteNumbers) {
  const auto r = run_cli("fk --q 1e-320,0,0,0,0,0");
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(r.out.find("not finite"), std::string::npos) << r.out;
}

// --- checkpoints ------------------------------------------------------------------------------

// a finished 2-generation run's directory, with its checkpoint edited by `damage`
template <class Damage>
fs::path damaged_run(const std::string& name, Damage damage) {
  const fs::path out = fresh_dir("damaged_" + name);
  const auto r = run_cli("tune paper-linear --np 4 --generations 2 --quiet --out " + out.string());
  EXPECT_EQ(r.exit_code, 0) << r.out;
  nlohmann::json cp = read_json(out / "checkpoint.json");
  damage(cp);
  fs::remove_all(out);
  fs::create_directories(out);
  std::ofstream(out / "checkpoint.json") << cp.dump();
  return out;
}

struct Damage {
  const char* name;
  void (*apply)(nlohmann::json&);
  const char* message;
};

void PrintTo(const Damage& d, std::ostream* os) {
  *os << d.name;
}

class DamagedCheckpoint : public ::testing::TestWithParam<Damage> {};

TEST_P(DamagedCheckpoint, IsRefusedNamingTheFieldAndLeftAsItWas) {
  const Damage& d = GetParam();
  const fs::path out = damaged_run(d.name, d.apply);
  const std::string before = directory_state(out);
  // three generations: a resumed run that went on would evolve the damaged population
  const auto r = run_cli("tune paper-linear --np 4 --generations 2 --resume --out " + out.string());
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_EQ(r.out.rfind("urtrace: --resume: the checkpoint '" + (out / "checkpoint.json").string() +
                            "' cannot be resumed: ",
                        0),
            0u)
      << r.out;
  EXPECT_NE(r.out.find(d.message), std::string::npos) << r.out;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  EXPECT_EQ(directory_state(out), before);
}

const std::vector<Damage> kDamages = {
    // once SIGSEGV
    {"empty_history", [](nlohmann::json& c) { c["history"] = nlohmann::json::array(); },
     "history has 0 entries, the run needs from 1 to 3"},
    // once a hang (DE draws three distinct others)
    {"two_members",
     [](nlohmann::json& c) {
       auto& p = c["algorithm"]["population"];
       for (const char* k : {"x", "f"}) p[k] = nlohmann::json{p[k][0], p[k][1]};
     },
     "algorithm.population.x has 2 entries, the run needs 4"},
    // once resumed into "best iae -1"
    {"negative_best", [](nlohmann::json& c) { c["algorithm"]["population"]["best_f"] = -1; },
     "algorithm.population.best_f = -1 differs from the history's best"},
    {"best_not_its_fitness",
     [](nlohmann::json& c) {
       const double f = c["algorithm"]["population"]["best_f"];
       c["algorithm"]["population"]["best_f"] = f / 2;
       c["history"].back()["best"] = f / 2;
     },
     "is not the fitness of its best_x, "},
    // once cut the run short
    {"generation_1e9", [](nlohmann::json& c) { c["history"].back()["generation"] = 1000000000; },
     "history[2].generation must lie in [2, 2], got 1000000000"},
    {"garbage_engine", [](nlohmann::json& c) { c["algorithm"]["engine"] = "garbage 1 2 3"; },
     "algorithm.engine is not a random-engine state"},
    {"member_not_a_number",
     [](nlohmann::json& c) { c["algorithm"]["population"]["x"][1][3] = "nan"; },
     "algorithm.population.x[1][3] must be a finite number, got \"nan\""},
    {"member_outside_the_box",
     [](nlohmann::json& c) { c["algorithm"]["population"]["x"][0][0] = 1e9; },
     "algorithm.population.x[0][0] = 1e+09 lies outside the bounds [0, 10000]"},
    {"wrong_dimension", [](nlohmann::json& c) { c["algorithm"]["population"]["x"][0].erase(0); },
     "algorithm.population.x[0] has 17 entries, the run needs 18"},
    {"evaluations_off", [](nlohmann::json& c) { c["evaluations"] = 7; },
     "evaluations must lie in [12, 12], got 7"},
    {"not_an_object", [](nlohmann::json& c) { c["fingerprint"] = 3; },
     "fingerprint must be an object, got 3"},
    // issue 18: checkpoints that lied and were resumed. Counts that claim the budget (once an
    // immediate `budget` stop reporting evaluations never made)
    {"counts_claim_the_budget",
     [](nlohmann::json& c) {
       c["history"][0]["evaluations"] = 10;
       c["history"][1]["evaluations"] = 11;
     },
     "history[0].evaluations = 10, but the initial population costs np = 4 evaluations"},
    {"a_generation_of_more_than_np", [](nlohmann::json& c) { c["history"][1]["evaluations"] = 9; },
     "history[1].evaluations = 9 is more than np = 4 after the generation before's 4"},
    // fitness values not their members' (once resumed into other results)
    {"every_fitness_1e300",
     [](nlohmann::json& c) {
       for (auto& f : c["algorithm"]["population"]["f"]) f = 1e300;
     },
     "algorithm.population.f[0] = 1.0000000000000001e+300 is not the fitness of its member"},
    {"every_fitness_the_best",
     [](nlohmann::json& c) {
       auto& p = c["algorithm"]["population"];
       int changed = 0;
       for (auto& f : p["f"])
         if (f != p["best_f"]) f = p["best_f"], ++changed;
       ASSERT_GT(changed, 0);
     },
     "is not the fitness of its member"},
    {"negative_mean", [](nlohmann::json& c) { c["history"][1]["mean"] = -1; },
     "history[1].mean = -1 is below the best"},
    // a well-formed engine state, altered: only the digest tells
    {"engine_altered",
     [](nlohmann::json& c) {
       std::string e = c["algorithm"]["engine"];
       char& digit = e[e.find(' ') - 1];  // the first word's last digit, one less (or 1)
       digit = digit == '0' ? '1' : char(digit - 1);
       c["algorithm"]["engine"] = e;
     },
     "digest_fnv1a64 = "},
    {"no_digest", [](nlohmann::json& c) { c.erase("digest_fnv1a64"); },
     "digest_fnv1a64 is missing"},
};

INSTANTIATE_TEST_SUITE_P(Issue13, DamagedCheckpoint, ::testing::ValuesIn(kDamages),
                         [](const ::testing::TestParamInfo<Damage>& i) { return i.param.name; });

TEST(Issue13, PlanTuneRefusesADirectoryHoldingATuneCheckpoint) {
  const fs::path out = fresh_dir("plan_over_tune");
  ASSERT_EQ(
      run_cli("tune paper-linear --np 4 --generations 1 --quiet --out " + out.string()).exit_code,
      0);
  const std::string before = directory_state(out);
  const auto r =
      run_cli("plan paper-apf --tune --np 4 --generations 1 --quiet --out " + out.string());
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("already holds a tuning checkpoint"), std::string::npos) << r.out;
  EXPECT_EQ(directory_state(out), before);
}

// --- the run directory --------------------------------------------------------------------------

TEST(Issue13, ASecondWriterIsRefusedNamingTheHolder) {
  const fs::path out = fresh_dir("locked");
  fs::create_directories(out);
  // another urtrace holds the directory (as `tune` does while it runs)
  const int fd = ::open((out / ".urtrace.lock").c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  const std::string holder = "urtrace tune (pid 4242)\n";
  ASSERT_EQ(::write(fd, holder.data(), holder.size()), ssize_t(holder.size()));
  const std::string before = directory_state(out);
  for (const char* command : {"tune paper-linear --np 4 --generations 1", "track paper-linear",
                              "plan paper-apf", "step"}) {
    const auto r = run_cli(std::string(command) + " --out " + out.string());
    EXPECT_EQ(r.exit_code, 2) << command << ": " << r.out;
    EXPECT_NE(r.out.find("--out: '" + out.string() + "' is in use by urtrace tune (pid 4242)"),
              std::string::npos)
        << r.out;
    EXPECT_EQ(directory_state(out), before) << command;
  }
  ::close(fd);
  // released, the directory is free again and the lock file goes with the run
  const auto r = run_cli("track paper-linear --out " + out.string());
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_FALSE(fs::exists(out / ".urtrace.lock"));
}

TEST(Issue13, ASymlinkPlantedInOutIsReplacedNeverFollowed) {
  const fs::path out = fresh_dir("planted");
  fs::create_directories(out);
  const fs::path victim = testing::scratch_dir() / "victim.txt";
  std::ofstream(victim) << "precious\n";
  fs::create_symlink(victim, out / "summary.json");
  fs::create_symlink(victim, out / "log.csv");
  ASSERT_EQ(run_cli("track paper-linear --out " + out.string()).exit_code, 0);
  std::ifstream in(victim);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "precious");
  EXPECT_FALSE(fs::is_symlink(out / "summary.json"));
  EXPECT_FALSE(fs::is_symlink(out / "log.csv"));
  EXPECT_EQ(read_json(out / "summary.json")["status"], "completed");
}

TEST(Issue13, TemporariesAKilledRunLeftAreRemovedAndTheSummaryIsWrittenLast) {
  const fs::path out = fresh_dir("stale");
  fs::create_directories(out);
  std::ofstream(out / ".log.csv.urtrace-tmp-a1b2c3") << "half a log";
  std::ofstream(out / ".notes.tmp-keep") << "not ours";    // not a temporary's name: kept
  std::ofstream(out / ".notes.tmp-a1b2c3") << "a user's";  // another program's: kept
  std::ofstream(out / "summary.json") << "{\"status\": \"an older run\"}";
  // a directory where the run writes log.csv: refused before the run (issue 18; it once failed
  // while writing, exit 1), the older run's files as they were. (A failure while writing is
  // WriteRunFiles.AFailureWhileWritingLeavesNoSummary in tests/io.)
  fs::create_directories(out / "log.csv");
  const auto failed = run_cli("track paper-linear --out " + out.string());
  EXPECT_EQ(failed.exit_code, 2) << failed.out;
  EXPECT_EQ(read_json(out / "summary.json")["status"], "an older run");
  EXPECT_FALSE(fs::exists(out / ".log.csv.urtrace-tmp-a1b2c3"));
  EXPECT_TRUE(fs::exists(out / ".notes.tmp-keep"));
  EXPECT_TRUE(fs::exists(out / ".notes.tmp-a1b2c3"));
  for (const auto& e : fs::directory_iterator(out))
    EXPECT_FALSE(e.path().filename().string().find(".urtrace-tmp-") != std::string::npos)
        << e.path();
  fs::remove(out / "log.csv");
  const auto ok = run_cli("track paper-linear --out " + out.string());
  EXPECT_EQ(ok.exit_code, 0) << ok.out;
  EXPECT_EQ(read_json(out / "summary.json")["status"], "completed");
}

}  // namespace
}  // namespace urtrace
