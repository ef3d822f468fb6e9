// Issue 18's cases, one regression test each, through the CLI: user strings that reached a robot
// program or a page unescaped, exports of a run that was not the one tracked, plans that called
// themselves clear, the study's directory, output paths and run files of every kind. (The
// checkpoints that lied are DamagedCheckpoint cases in cli_reliability_test.cpp; the report's
// script injection in a real browser is tests/report/browser_test.cjs.)

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include "support.hpp"
#include "urtrace/io/format.hpp"
#include "urtrace/scenario/scenario.hpp"

namespace urtrace {
namespace {

namespace fs = std::filesystem;
using testing::directory_state;
using testing::fresh_dir;
using testing::read_json;
using testing::run_cli;

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// a scenario file: built-in `base` with its name line replaced by `name_line`
fs::path scenario_named(const std::string& file, const std::string& base,
                        const std::string& name_line) {
  std::string text = builtin_scenario_text(base);
  const std::string old = "name = \"" + base + "\"";
  text.replace(text.find(old), old.size(), name_line);
  const fs::path p = testing::scratch_dir() / file;
  write_text(p, text);
  return p;
}

// a track run of paper-linear into `name` (built-in scenario unless `scenario` is given)
fs::path tracked(const std::string& name, const std::string& scenario = "paper-linear") {
  const fs::path out = fresh_dir(name);
  const auto r = run_cli("--quiet track '" + scenario + "' --out " + out.string());
  EXPECT_EQ(r.exit_code, 0) << r.out;
  return out;
}

// the summary's hash of `file` brought up to date with its (edited) content, as an editor who
// knew the scheme would: the checks behind the hash must still hold
void rehash(const fs::path& dir, const std::string& file) {
  nlohmann::json s = read_json(dir / "summary.json");
  s["files_fnv1a64"][file] = text_fnv1a64(read_text(dir / file));
  write_text(dir / "summary.json", s.dump(2));
}

// ---- injection ---------------------------------------------------------------------------------

// a name that tries every way out of a one-line comment: LF, CR, a quote, the comment characters
// of URScript, YAML and CSV, YAML's own line breaks (U+0085, U+2028) and a terminal escape
const char* const kHostileName =
    "name = \"Evil\\nset_standard_digital_out(0, True)\\r\\nmovej([0,0,0,0,0,0], a=40, v=3)"
    "\\n# \\\"quoted\\\" 'single' , comma\\u0085nel\\u2028ls\\u001b[31mred\"";

TEST(Issue18, AScenarioNameCannotAddStatementsKeysOrRowsToAnExport) {
  const fs::path evil =
      tracked("inject_evil", scenario_named("evil.toml", "paper-linear", kHostileName).string());
  const fs::path plain = tracked(
      "inject_plain", scenario_named("plain.toml", "paper-linear", "name = \"plain\"").string());
  for (const char* format : {"urscript", "ros-yaml", "csv"}) {
    SCOPED_TRACE(format);
    const fs::path a = testing::scratch_dir() / (std::string("evil.") + format);
    const fs::path b = testing::scratch_dir() / (std::string("plain.") + format);
    const auto r =
        run_cli("export " + evil.string() + " --format " + format + " --out " + a.string());
    ASSERT_EQ(r.exit_code, 0) << r.out;
    ASSERT_EQ(run_cli("export " + plain.string() + " --format " + format + " --out " + b.string())
                  .exit_code,
              0);
    // the stdout line escapes the name as track's does
    EXPECT_EQ(r.out.find('\x1b'), std::string::npos) << r.out;
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
    // the same run under another name: the files differ in their header line only
    const std::string ta = read_text(a), tb = read_text(b);
    EXPECT_EQ(ta.find('\r'), std::string::npos);
    for (unsigned char c : ta) EXPECT_LT(c, 0x80) << "a byte outside ASCII";
    const auto la = lines_of(ta), lb = lines_of(tb);
    ASSERT_EQ(la.size(), lb.size());
    int differing = 0;
    for (std::size_t i = 0; i < la.size(); ++i)
      if (la[i] != lb[i]) {
        ++differing;
        EXPECT_NE(la[i].find("# urtrace"), std::string::npos) << la[i];
        EXPECT_NE(la[i].find("Evil\\nset_standard_digital_out(0, True)\\r\\nmovej"),
                  std::string::npos)
            << la[i];
      }
    EXPECT_EQ(differing, 1);
  }
}

TEST(Issue18, AProgramNameThatIsAKeywordOrTheProgramsOwnNameIsRefused) {
  const fs::path run = tracked("program_names");
  for (const char* name :
       {"end", "def", "while", "END", "While", "True", "servoj", "knot_Q", "Ceil"}) {
    const auto r = run_cli("export " + run.string() + " --format urscript --check-only " +
                           "--program-name " + name);
    EXPECT_EQ(r.exit_code, 2) << name << ": " << r.out;
    EXPECT_EQ(r.out.rfind(std::string("urtrace: --program-name: '") + name + "' is a ", 0), 0u)
        << r.out;
  }
  EXPECT_EQ(run_cli("export " + run.string() +
                    " --format urscript --check-only --program-name "
                    "endless")
                .exit_code,
            0);
}

TEST(Issue18, TopicsROSForbidsAreRefusedAndAnEmptyTopicIsNotTheDefault) {
  const fs::path run = tracked("topics");
  for (const char* topic : {"''", "/a//b", "/a/b/", "/1abc", "a/b", "/a__b", "/a-b"}) {
    const auto r =
        run_cli("export " + run.string() + " --format mcap --check-only --topic " + topic);
    EXPECT_EQ(r.exit_code, 2) << topic << ": " << r.out;
    EXPECT_EQ(r.out.rfind("urtrace: --topic: '", 0), 0u) << r.out;
  }
  EXPECT_EQ(run_cli("export " + run.string() + " --format mcap --check-only --topic /arm/cmd_2")
                .exit_code,
            0);
}

TEST(Issue18, AReportInlinesNoUserStringThatCouldEndItsScripts) {
  const fs::path scenario = fs::path(URTRACE_SOURCE_DIR) / "tests/report/hostile.toml";
  for (const std::string command : {"track", "plan"}) {
    SCOPED_TRACE(command);
    const fs::path out = fresh_dir("hostile_report_" + command);
    ASSERT_EQ(run_cli("--quiet " + command + " " + scenario.string() + " --out " + out.string())
                  .exit_code,
              0);
    ASSERT_EQ(run_cli("report " + out.string()).exit_code, 0);
    const std::string html = read_text(out / "report.html");
    // three scripts (the data, plotly, the viewer), in any case, and nothing else opens or ends
    // one
    EXPECT_EQ(count(lower(html), "<script"), 3u);
    EXPECT_EQ(count(lower(html), "</script"), 3u);
    // the data holds no '<' at all (the plan's obstacle name is there, escaped)
    const std::size_t begin = html.find("<script id=\"urtrace-data\"");
    const std::size_t end = html.find("</script>", begin);
    const std::string data = html.substr(begin, end - begin);
    EXPECT_EQ(data.find('<', 1), std::string::npos);
    if (command == "plan") {
      EXPECT_NE(data.find("\\u003c/ScRiPt \\u003e\\u003cimg src=x onerror=window.__urtracePwned=4"),
                std::string::npos);
    }
    // the page's text shows the name, escaped
    EXPECT_NE(html.find("&lt;/SCRIPT&gt;&lt;img src=x onerror=window.__urtracePwned=1&gt;"),
              std::string::npos);
    EXPECT_NE(
        html.find("&lt;ScRiPt&gt;window.__urtracePwned=2&lt;/sCrIpT&gt; &amp; &#39;quotes&#39;"),
        std::string::npos);
    EXPECT_EQ(html.find("<img"), std::string::npos);
    EXPECT_EQ(html.find("<svg onload"), std::string::npos);
  }
}

// ---- the export is of the run
// ---------------------------------------------------------------------

TEST(Issue18, AScenarioEditedAfterTheRunIsRefusedNamingTheFile) {
  const fs::path file = scenario_named("edited.toml", "paper-linear", "name = \"edited\"");
  const fs::path run = tracked("edited_run", file.string());
  std::string text = read_text(file);
  text.replace(text.find("to_m = [0.45, 0.138, 0.3]"), 25, "to_m = [0.45, 0.100, 0.3]");
  write_text(file, text);
  const auto r = run_cli("export " + run.string() + " --format csv --check-only");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find(file.string() + ": is not the scenario the run was made from"),
            std::string::npos)
      << r.out;
}

TEST(Issue18, ARelativeScenarioPathExportsTheSameTrajectoryFromAnyDirectory) {
  const fs::path dir = fresh_dir("relative");
  fs::create_directories(dir / "elsewhere");
  write_text(dir / "s.toml", builtin_scenario_text("paper-linear"));
  // a different file of the same name where a cwd-relative lookup would find it
  write_text(dir / "elsewhere" / "s.toml", builtin_scenario_text("paper-circular"));
  // tracked from `dir` with a relative path, exported from `dir` and from `dir/elsewhere`
  const std::string cli = URTRACE_CLI;
  ASSERT_EQ(
      std::system(("cd " + dir.string() + " && " + cli + " --quiet track s.toml --out run && " +
                   cli + " export run --format csv --out a.csv >/dev/null")
                      .c_str()),
      0);
  ASSERT_EQ(std::system(("cd " + (dir / "elsewhere").string() + " && " + cli +
                         " export ../run --format csv --out b.csv >/dev/null")
                            .c_str()),
            0);
  EXPECT_EQ(read_text(dir / "a.csv"), read_text(dir / "elsewhere" / "b.csv"));
}

TEST(Issue18, ADamagedLogIsRefusedByItsHashAndEverySampleIsChecked) {
  const fs::path run = tracked("damaged_log");
  const std::string log = read_text(run / "log.csv");
  const auto header = lines_of(log).front();
  int q2 = 0;
  {
    std::istringstream h(header);
    int c = 0;
    for (std::string cell; std::getline(h, cell, ','); ++c)
      if (cell == "q2_rad") q2 = c;
  }
  // row 104 lies between 125 Hz set-points (every 8th 1 kHz sample)
  for (const char* value : {"3.0", "1e308", "-inf", "nan"}) {
    SCOPED_TRACE(value);
    auto lines = lines_of(log);
    std::vector<std::string> cells;
    std::istringstream in(lines[103]);
    for (std::string cell; std::getline(in, cell, ',');) cells.push_back(cell);
    cells[std::size_t(q2)] = value;
    std::string row;
    for (std::size_t c = 0; c < cells.size(); ++c) row += (c ? "," : "") + cells[c];
    lines[103] = row;
    std::string damaged;
    for (const auto& l : lines) damaged += l + "\n";
    write_text(run / "log.csv", damaged);
    auto r =
        run_cli("export " + run.string() + " --format csv --trajectory simulated --check-only");
    EXPECT_EQ(r.exit_code, 2) << r.out;
    EXPECT_NE(r.out.find("log.csv: differs from the file its run wrote"), std::string::npos)
        << r.out;
    // with its hash brought up to date, the sample itself is refused, by row
    rehash(run, "log.csv");
    r = run_cli("export " + run.string() + " --format csv --trajectory simulated --check-only");
    EXPECT_EQ(r.exit_code, 2) << r.out;
    EXPECT_NE(r.out.find("log.csv"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(std::string("log.csv:104: q2_rad = ") +
                         (std::string(value) == "3.0" ? "3 is 4." : "")),
              std::string::npos)
        << r.out;
  }
}

TEST(Issue18, ALogWhoseTimeStepOverflowsTheSetPointsIsRefused) {
  const fs::path run = tracked("time_step");
  auto lines = lines_of(read_text(run / "log.csv"));
  std::string damaged = lines[0] + "\n";
  for (std::size_t i = 1; i < lines.size(); ++i)
    damaged += std::to_string((i - 1) * 1000000) + lines[i].substr(lines[i].find(',')) + "\n";
  write_text(run / "log.csv", damaged);
  rehash(run, "log.csv");
  const auto r =
      run_cli("export " + run.string() + " --format csv --trajectory simulated --check-only");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("log.csv: row 3: the time step 1e+06 s is not the run's 0.001 s"),
            std::string::npos)
      << r.out;
}

TEST(Issue18, SummaryFieldsOfTheWrongTypeAreNamedByFileAndField) {
  const fs::path run = tracked("wrong_types");
  const nlohmann::json good = read_json(run / "summary.json");
  struct Edit {
    const char* pointer;
    nlohmann::json value;
    const char* message;
  };
  const std::vector<Edit> edits = {
      {"/reference/samples", 1e300,
       "/reference/samples: expected an integer in [2, 600000], got the number 1e+300"},
      {"/reference/samples", "2001",
       "/reference/samples: expected an integer in [2, 600000], got a string"},
      {"/scenario/name", nlohmann::json::array({1}),
       "/scenario/name: expected a string, got array"},
      {"/reference/start_q_rad/2", "x",
       "/reference/start_q_rad/2: expected a finite number, got a string"}};
  for (const Edit& e : edits) {
    nlohmann::json s = good;
    s[nlohmann::json::json_pointer(e.pointer)] = e.value;
    write_text(run / "summary.json", s.dump());
    const auto r = run_cli("export " + run.string() + " --format csv --check-only");
    EXPECT_EQ(r.exit_code, 2) << r.out;
    EXPECT_NE(r.out.find((run / "summary.json").string() + ": " + e.message), std::string::npos)
        << r.out;
  }
}

// ---- plans --------------------------------------------------------------------------------------

fs::path contour_scenario(const std::string& file, const std::string& replace,
                          const std::string& with) {
  std::string text = builtin_scenario_text("paper-pdc-apf");
  text.replace(text.find(replace), replace.size(), with);
  const fs::path p = testing::scratch_dir() / file;
  write_text(p, text);
  return p;
}

TEST(Issue18, AContourPlanWhoseArmEntersAnObstacleIsACollisionNamingItAndWhere) {
  // a post through the circle's centre: the tool's bent contour keeps clear of it, the forearm
  // sweeping over the centre does not
  const fs::path file = contour_scenario(
      "post.toml",
      "name = \"sphere\"\ntype = \"sphere\"\ncenter_m = [0.1, 0.4, 0.27]\nradius_m = 0.04",
      "name = \"Post\"\ntype = \"capsule\"\nfrom_m = [0.1, 0.0, 0.0]\nto_m = [0.1, 0.0, "
      "0.6]\nradius_m = 0.05");
  const fs::path out = fresh_dir("post");
  const auto r = run_cli("plan " + file.string() + " --out " + out.string());
  EXPECT_EQ(r.exit_code, 0) << r.out;
  const auto s = read_json(out / "summary.json");
  EXPECT_EQ(s["status"], "collision");
  EXPECT_EQ(s["clearance_ok"], false);
  EXPECT_LT(s["arm_min_clearance_m"].get<double>(), 0);
  EXPECT_NE(s["detail"].get<std::string>().find("enters obstacle 'Post' by "), std::string::npos)
      << s["detail"];
  EXPECT_NE(r.out.find("enters obstacle 'Post'"), std::string::npos) << r.out;
  // and nothing exports it
  const auto e = run_cli("export " + out.string() + " --format csv --check-only");
  EXPECT_EQ(e.exit_code, 2) << e.out;
  EXPECT_NE(e.out.find("the plan's status is 'collision', not 'reached'"), std::string::npos)
      << e.out;
}

TEST(Issue18, AContourPlanWithAPointOutOfReachIsInfeasibleNamingThePoint) {
  const fs::path file = contour_scenario("far.toml", "influence_m = 0.08", "influence_m = 10");
  const fs::path out = fresh_dir("far");
  const auto r = run_cli("plan " + file.string() + " --out " + out.string());
  EXPECT_EQ(r.exit_code, 3) << r.out;
  EXPECT_NE(r.out.find("urtrace: plan: the bent contour's point 0 ("), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("is out of the arm's reach"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out));
}

// ---- the paper study's directory ------------------------------------------------------------

TEST(Issue18, APaperStudyTakesTheRunDirectoryLock) {
  const fs::path out = fresh_dir("paper_locked");
  fs::create_directories(out);
  const int fd = ::open((out / ".urtrace.lock").c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  ASSERT_EQ(::write(fd, "urtrace paper (pid 1)\n", 22), 22);
  const auto r = run_cli("paper --quick --out " + out.string());
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("is in use by urtrace paper (pid 1)"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out / "parts"));
  ::close(fd);
}

TEST(Issue18, PaperCoresAreBounded) {
  const fs::path out = fresh_dir("paper_cores");
  for (const char* cores : {"5000", "1025", "-1"}) {
    const auto r =
        run_cli(std::string("paper --quick --cores ") + cores + " --out " + out.string());
    EXPECT_EQ(r.exit_code, 2) << r.out;
    EXPECT_NE(r.out.find("urtrace: --cores: between 1 and 1024 (0: every core), got " +
                         std::string(cores)),
              std::string::npos)
        << r.out;
    EXPECT_FALSE(fs::exists(out));
  }
}

// ---- output paths and run files ---------------------------------------------------------------

TEST(Issue18, AnExportNeverReplacesTheRunsOwnFilesNorAnythingButARegularFile) {
  const fs::path scenario = scenario_named("own.toml", "paper-linear", "name = \"own\"");
  const fs::path run = tracked("own_files", scenario.string());
  const std::string before = directory_state(run) + read_text(scenario);
  const fs::path fifo = testing::scratch_dir() / "a_fifo";
  fs::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  const fs::path dir = fresh_dir("an_existing_dir");
  fs::create_directories(dir);
  struct Out {
    std::string path, message;
  };
  const std::vector<Out> outs = {
      {(run / "summary.json").string(), "a file of the run being exported"},
      {(run / "log.csv").string(), "a file of the run being exported"},
      {scenario.string(), "a file of the run being exported"},
      {fifo.string(), "is a FIFO"},
      {dir.string(), "is a directory"},
      {".", "names a directory, not a file"},
      {(dir / "missing" / "x.csv").string(), "does not exist"},
      {"/proc/urtrace-x", "cannot create a file in '/proc'"}};
  for (const Out& o : outs) {
    const auto r = run_cli("export " + run.string() + " --format csv --out " + o.path);
    EXPECT_EQ(r.exit_code, 2) << o.path << ": " << r.out;
    EXPECT_EQ(r.out.rfind("urtrace: --out: ", 0), 0u) << r.out;
    EXPECT_NE(r.out.find(o.message), std::string::npos) << r.out;
  }
  // a free name inside the run directory is fine
  const auto r =
      run_cli("export " + run.string() + " --format csv --out " + (run / "summary").string());
  EXPECT_EQ(r.exit_code, 0) << r.out;
  fs::remove(run / "summary");
  fs::remove(run / "summary.summary.json");
  EXPECT_EQ(directory_state(run) + read_text(scenario), before);
  struct stat st {};
  ASSERT_EQ(::lstat(fifo.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
}

TEST(Issue18, RunFilesThatAreNotRegularFilesAreRefusedWithoutBlocking) {
  const fs::path run = tracked("fifo_log");
  // a FIFO at log.csv (export), at summary.json (report), /dev/zero at log.csv: each refused at
  // once (`timeout` turns a hang into a failure instead of a stuck suite)
  fs::remove(run / "log.csv");
  ASSERT_EQ(::mkfifo((run / "log.csv").c_str(), 0644), 0);
  auto r = run_cli("export " + run.string() + " --format csv --trajectory simulated --check-only");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("log.csv': it is a FIFO, not a regular file"), std::string::npos) << r.out;
  fs::remove(run / "log.csv");
  fs::create_symlink("/dev/zero", run / "log.csv");
  r = run_cli("export " + run.string() + " --format csv --trajectory simulated --check-only");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("log.csv': it is a device, not a regular file"), std::string::npos) << r.out;
  fs::remove(run / "summary.json");
  ASSERT_EQ(::mkfifo((run / "summary.json").c_str(), 0644), 0);
  r = run_cli("report " + run.string());
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("summary.json': it is a FIFO, not a regular file"), std::string::npos)
      << r.out;
}

TEST(Issue18, InputFaultsOnceInternalErrorsAreExitTwoNamingTheFile) {
  // a report of a symlink loop
  const fs::path loop = fresh_dir("loop");
  fs::create_directories(loop);
  fs::create_symlink(loop / "b", loop / "a");
  fs::create_symlink(loop / "a", loop / "b");
  auto r = run_cli("report " + (loop / "a").string());
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("is not a directory (Too many levels of symbolic links)"), std::string::npos)
      << r.out;
  // a non-empty directory where track writes summary.json
  const fs::path out = fresh_dir("dir_at_summary");
  fs::create_directories(out / "summary.json" / "inside");
  r = run_cli("track paper-linear --out " + out.string());
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("summary.json' is a directory, where the run writes a file"),
            std::string::npos)
      << r.out;
  EXPECT_TRUE(fs::exists(out / "summary.json" / "inside"));
  // a report of a log with a header and no rows
  const fs::path run = tracked("header_only");
  write_text(run / "log.csv", lines_of(read_text(run / "log.csv")).front() + "\n");
  r = run_cli("report " + run.string());
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("log.csv: 0 data rows; a run's file has at least 2"), std::string::npos)
      << r.out;
  EXPECT_FALSE(fs::exists(run / "report.html"));
}

TEST(Issue18, AHardLinkAtTheLockNameIsRefusedAndItsTargetLeftAlone) {
  const fs::path out = fresh_dir("hard_link_lock");
  fs::create_directories(out);
  const fs::path victim = testing::scratch_dir() / "victim.txt";
  write_text(victim, "precious\n");
  fs::create_hard_link(victim, out / ".urtrace.lock");
  const auto r = run_cli("track paper-linear --out " + out.string());
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find(".urtrace.lock' is not urtrace's lock file (a file with another hard link)"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(read_text(victim), "precious\n");
  EXPECT_FALSE(fs::exists(out / "summary.json"));
}

}  // namespace
}  // namespace urtrace
