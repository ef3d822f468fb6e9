#include "urtrace/io/format.hpp"

#include <algorithm>
#include <bit>
#include <cfloat>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/resource.h>
#include <sys/stat.h>

#include "support.hpp"
#include "urtrace/error.hpp"
#include "urtrace/io/json.hpp"
#include "urtrace/io/run_directory.hpp"

namespace urtrace {
namespace {

namespace fs = std::filesystem;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

// ---- format_double: shortest round-trip text ----

TEST(FormatDouble, ZeroKeepsItsSign) {
  EXPECT_EQ(format_double(0.0), "0");
  EXPECT_EQ(format_double(-0.0), "-0");
}

TEST(FormatDouble, DenormalsHugeValuesAndNonFiniteValues) {
  EXPECT_EQ(format_double(1e-320), "1e-320");  // a denormal: shortest text, not %g's 9.99989e-321
  EXPECT_EQ(format_double(std::numeric_limits<double>::denorm_min()), "5e-324");
  EXPECT_EQ(format_double(DBL_MIN), "2.2250738585072014e-308");
  EXPECT_EQ(format_double(DBL_MAX), "1.7976931348623157e+308");
  EXPECT_EQ(format_double(-1e300), "-1e+300");
  EXPECT_EQ(format_double(1e21), "1e+21");
  EXPECT_EQ(format_double(kInf), "inf");
  EXPECT_EQ(format_double(-kInf), "-inf");
  EXPECT_EQ(format_double(kNan), "nan");
}

TEST(FormatDouble, IsTheShortestTextThatRoundTrips) {
  EXPECT_EQ(format_double(0.1), "0.1");
  EXPECT_EQ(format_double(0.1 + 0.2), "0.30000000000000004");
  EXPECT_EQ(format_double(1.0 / 3), "0.3333333333333333");
  EXPECT_EQ(format_double(100), "100");
  EXPECT_EQ(format_double(1e23), "1e+23");
  EXPECT_EQ(format_double(9007199254740993.0), "9007199254740992");  // 2^53 + 1 rounds to 2^53
  EXPECT_EQ(format_double(-2.5e-7), "-2.5e-07");
}

TEST(FormatDouble, RoundTripsBitForBitThroughTheProjectsOwnParser) {
  // random bit patterns cover every exponent, denormals included; plus the edges
  std::mt19937_64 rng(2024);
  std::vector<double> values{
      0.0,     -0.0,    1e-320,   -4e-320, std::numeric_limits<double>::denorm_min(),
      DBL_MIN, DBL_MAX, -DBL_MAX, 1.0,     0.1};
  for (int i = 0; i < 20000; ++i) {
    const double v = std::bit_cast<double>(rng());
    if (std::isfinite(v)) values.push_back(v);
  }
  int denormals = 0;
  for (double v : values) {
    const std::string text = format_double(v);
    const double back = parse_number_list("--x", text, 1)[0];
    ASSERT_TRUE(same_bits(back, v)) << text;
    denormals += std::fpclassify(v) == FP_SUBNORMAL;
    // never longer than the 24 characters of "-2.2250738585072014e-308" (17 digits in the
    // scientific form; a fixed form is chosen only where it is no longer)
    ASSERT_LE(text.size(), 24u) << text;
  }
  EXPECT_GE(denormals, 3);  // the case the parser once refused (ERANGE on denormals)
}

// ---- format_number: %g with a number of significant digits ----

TEST(FormatNumber, ZeroDenormalsAndHugeValues) {
  EXPECT_EQ(format_number(0), "0");
  EXPECT_EQ(format_number(-0.0), "-0");
  // 1e-320 is a denormal whose nearest double is 9.99988671826831e-321
  EXPECT_EQ(format_number(1e-320), "9.99989e-321");
  EXPECT_EQ(format_number(std::numeric_limits<double>::denorm_min()), "4.94066e-324");
  EXPECT_EQ(format_number(DBL_MAX), "1.79769e+308");
  EXPECT_EQ(format_number(-1e300), "-1e+300");
  EXPECT_EQ(format_number(123456789), "1.23457e+08");
  EXPECT_EQ(format_number(0.0001), "0.0001");
  EXPECT_EQ(format_number(0.00001), "1e-05");
  EXPECT_EQ(format_number(kInf), "inf");
  EXPECT_EQ(format_number(-kInf), "-inf");
  EXPECT_EQ(format_number(kNan), "nan");
}

TEST(FormatNumber, RoundsToNearestWithTiesToEven) {
  // exact binary ties round to the even digit; values just below a tie round down
  EXPECT_EQ(format_number(0.125, 2), "0.12");
  EXPECT_EQ(format_number(0.375, 2), "0.38");
  EXPECT_EQ(format_number(2.5, 1), "2");
  EXPECT_EQ(format_number(3.5, 1), "4");
  EXPECT_EQ(format_number(0.15, 1), "0.1");     // 0.1499999999999999944...
  EXPECT_EQ(format_number(1.005, 3), "1");      // 1.00499999999999989..., trailing zeros dropped
  EXPECT_EQ(format_number(999999.5), "1e+06");  // a tie at 6 digits, up to the even 1000000
  EXPECT_EQ(format_number(999999.4), "999999");
  EXPECT_EQ(format_number(0.1, 17), "0.10000000000000001");
}

TEST(FormatNumber, ManyDigitsAreNotTruncated) {
  // %.50g of 1/3 is 52 characters; a fixed 40-character buffer once cut it to 39
  EXPECT_EQ(format_number(1.0 / 3, 50), "0.33333333333333331482961625624739099293947219848633");
  EXPECT_EQ(format_number(-DBL_MAX, 40), "-1.797693134862315708145274237317043567981e+308");
}

// ---- parse_number_list ----

TEST(ParseNumberList, TrimsBlanksAroundEveryItem) {
  EXPECT_EQ(parse_number_list("--q", " 1,\t2 , 3 ", 3), (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(parse_number_list("--q", "\t-4.5\t", 1), (std::vector<double>{-4.5}));
}

TEST(ParseNumberList, AcceptsEveryFormOfAFiniteDecimal) {
  const auto v = parse_number_list("--q", "+1,-0,1e3,.5,5.,1E-2", 6);
  EXPECT_EQ(v, (std::vector<double>{1, 0, 1000, 0.5, 5, 0.01}));
  EXPECT_TRUE(std::signbit(v[1]));
  // denormals and underflow are finite (strtod reports ERANGE for them)
  const auto tiny = parse_number_list("--q", "1e-320,5e-324,1e-310,1e-400", 4);
  EXPECT_TRUE(same_bits(tiny[0], 1e-320));
  EXPECT_TRUE(same_bits(tiny[1], std::numeric_limits<double>::denorm_min()));
  EXPECT_TRUE(same_bits(tiny[2], 1e-310));
  EXPECT_TRUE(same_bits(tiny[3], 0.0));
  EXPECT_EQ(parse_number_list("--q", "1.7976931348623157e308", 1)[0], DBL_MAX);
}

TEST(ParseNumberList, CountZeroAcceptsAnyLengthFromOne) {
  EXPECT_EQ(parse_number_list("--q", "7", 0), (std::vector<double>{7}));
  EXPECT_EQ(parse_number_list("--q", "1,2,3,4,5,6,7,8", 0).size(), 8u);
}

struct BadList {
  const char* text;
  std::size_t count;
  const char* message;
};

void PrintTo(const BadList& b, std::ostream* os) {
  *os << "'" << b.text << "' count " << b.count;
}

class ParseNumberListRefuses : public ::testing::TestWithParam<BadList> {};

TEST_P(ParseNumberListRefuses, WithBadInputNamingArgumentAndValue) {
  const BadList& b = GetParam();
  try {
    (void)parse_number_list("--q", b.text, b.count);
    FAIL() << "accepted '" << b.text << "'";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::BadInput);
    EXPECT_EQ(e.exit_code(), 2);
    EXPECT_EQ(std::string(e.what()), b.message);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cases, ParseNumberListRefuses,
    ::testing::Values(
        // empty items: nothing, a double comma, a trailing or leading comma, blanks only
        BadList{"", 0, "--q: empty value in ''"}, BadList{"1,,2", 3, "--q: empty value in '1,,2'"},
        BadList{"1,2,", 2, "--q: empty value in '1,2,'"},
        BadList{",1", 1, "--q: empty value in ',1'"},
        BadList{"1, \t,2", 3, "--q: empty value in '1, \t,2'"},
        // not numbers: another separator, words, a cut exponent, a blank inside, a suffix
        BadList{"1;2", 2, "--q: '1;2' is not a number"},
        BadList{"abc", 1, "--q: 'abc' is not a number"},
        BadList{"1e", 1, "--q: '1e' is not a number"},
        BadList{"1 2", 2, "--q: '1 2' is not a number"},
        BadList{"1,2x,3", 3, "--q: '2x' is not a number"},
        // numbers that are not finite, written or by overflow
        BadList{"inf", 1, "--q: 'inf' is not a finite number"},
        BadList{"0,-inf", 2, "--q: '-inf' is not a finite number"},
        BadList{"nan", 1, "--q: 'nan' is not a finite number"},
        BadList{"NaN", 1, "--q: 'NaN' is not a finite number"},
        BadList{"Infinity", 1, "--q: 'Infinity' is not a finite number"},
        BadList{"1e400", 1, "--q: '1e400' is not a finite number"},
        BadList{"-1e309", 1, "--q: '-1e309' is not a finite number"},
        // wrong counts: too few, too many
        BadList{"1,2", 3, "--q: expected 3 comma-separated values, got 2 in '1,2'"},
        BadList{"1,2,3,4", 3, "--q: expected 3 comma-separated values, got 4 in '1,2,3,4'"},
        BadList{" 5 ", 6, "--q: expected 6 comma-separated values, got 1 in ' 5 '"}));

// ---- write_file_atomic ----

// the names in a directory, sorted
std::vector<std::string> entries(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

fs::path empty_dir(const std::string& name) {
  const fs::path d = testing::fresh_dir(name);
  fs::create_directories(d);
  return d;
}

// calls write_file_atomic and returns the Error it must throw
Error write_must_fail(const fs::path& path, std::string_view content) {
  try {
    write_file_atomic(path, content);
  } catch (const Error& e) {
    return e;
  }
  ADD_FAILURE() << "writing " << path << " did not fail";
  return Error(ErrorKind::Internal, "");
}

TEST(WriteFileAtomic, ReplacesTheFileByteForByteAndLeavesNothingElse) {
  const fs::path dir = empty_dir("atomic_ok");
  const fs::path p = dir / "out.bin";
  write_file_atomic(p, "old");
  EXPECT_EQ(read_file(p), "old");
  const std::string content("a\0b\r\nc\n\xff", 8);  // NUL, CR LF, a high byte: binary as given
  write_file_atomic(p, content);
  EXPECT_EQ(read_file(p), content);
  write_file_atomic(dir / "empty", "");
  EXPECT_EQ(read_file(dir / "empty"), "");
  EXPECT_EQ(fs::file_size(dir / "empty"), 0u);
  EXPECT_EQ(entries(dir), (std::vector<std::string>{"empty", "out.bin"}));
}

TEST(WriteFileAtomic, ATargetThatIsADirectoryIsRefusedNamingItAndKeptIntact) {
  const fs::path dir = empty_dir("atomic_onto_dir");
  const fs::path target = dir / "target";
  fs::create_directory(target);
  write_file_atomic(target / "inside.txt", "kept");
  const Error e = write_must_fail(target, "new");
  EXPECT_EQ(e.kind(), ErrorKind::Internal);
  EXPECT_EQ(std::string(e.what()).rfind("cannot write " + target.string() + ": ", 0), 0u)
      << e.what();
  EXPECT_EQ(entries(dir), std::vector<std::string>{"target"});  // no temporary file left
  ASSERT_TRUE(fs::is_directory(target));
  EXPECT_EQ(entries(target), std::vector<std::string>{"inside.txt"});
  EXPECT_EQ(read_file(target / "inside.txt"), "kept");
}

TEST(WriteFileAtomic, AMissingParentIsRefusedNamingThePathAndCreatesNothing) {
  const fs::path dir = empty_dir("atomic_no_parent");
  for (const fs::path& p : {dir / "missing" / "out.txt", dir / "missing" / "deeper" / "out.txt"}) {
    const Error e = write_must_fail(p, "x");
    EXPECT_EQ(e.kind(), ErrorKind::Internal);
    EXPECT_EQ(std::string(e.what()).rfind("cannot write " + p.string() + ": ", 0), 0u) << e.what();
  }
  // a parent that is a regular file
  write_file_atomic(dir / "file", "old");
  const fs::path under_file = dir / "file" / "out.txt";
  const Error e = write_must_fail(under_file, "x");
  EXPECT_EQ(std::string(e.what()).rfind("cannot write " + under_file.string() + ": ", 0), 0u)
      << e.what();
  EXPECT_EQ(entries(dir), std::vector<std::string>{"file"});
  EXPECT_EQ(read_file(dir / "file"), "old");
}

// lowers the file-size limit of this process (root obeys it too) and ignores SIGXFSZ, so that a
// write beyond the limit fails with EFBIG; restores both
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    getrlimit(RLIMIT_FSIZE, &old_);
    rlimit lower = old_;
    lower.rlim_cur = std::min(bytes, old_.rlim_max);
    ok_ = setrlimit(RLIMIT_FSIZE, &lower) == 0;
    old_handler_ = std::signal(SIGXFSZ, SIG_IGN);
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &old_);
    std::signal(SIGXFSZ, old_handler_);
  }
  bool ok() const { return ok_; }

 private:
  rlimit old_{};
  bool ok_ = false;
  void (*old_handler_)(int) = nullptr;
};

TEST(WriteFileAtomic, AWriteThatFailsHalfwayLeavesTheOldFileAndNoTemporary) {
  const fs::path dir = empty_dir("atomic_half_written");
  const fs::path p = dir / "out.txt";
  write_file_atomic(p, "old content");
  const std::string big(1 << 16, 'n');
  {
    const FileSizeLimit limit(4096);
    ASSERT_TRUE(limit.ok());
    const Error e = write_must_fail(p, big);
    EXPECT_EQ(e.kind(), ErrorKind::Internal);
    EXPECT_EQ(std::string(e.what()).rfind("cannot write " + p.string() + ": ", 0), 0u) << e.what();
  }
  EXPECT_EQ(entries(dir), std::vector<std::string>{"out.txt"});
  EXPECT_EQ(read_file(p), "old content");
  write_file_atomic(p, big);  // the limit is gone again
  EXPECT_EQ(read_file(p), big);
}

TEST(WriteFileAtomic, ThreadsWritingOnePathNeverMixTheirContents) {
  // every call has a temporary file of its own: the last rename wins, whole
  const fs::path dir = empty_dir("atomic_threads");
  const fs::path p = dir / "shared";
  std::vector<std::string> contents;
  for (int t = 0; t < 4; ++t) contents.emplace_back(std::size_t(200000), char('a' + t));
  std::vector<std::thread> threads;
  std::vector<int> failures(contents.size(), 0);
  for (std::size_t t = 0; t < contents.size(); ++t)
    threads.emplace_back([&, t] {
      for (int k = 0; k < 30; ++k) try {
          write_file_atomic(p, contents[t]);
        } catch (const Error&) {
          ++failures[t];
        }
    });
  for (std::thread& t : threads) t.join();
  for (std::size_t t = 0; t < contents.size(); ++t) EXPECT_EQ(failures[t], 0) << "thread " << t;
  const std::string last = read_file(p);
  EXPECT_NE(std::find(contents.begin(), contents.end(), last), contents.end())
      << "mixed content of " << last.size() << " bytes";
  EXPECT_EQ(entries(dir), std::vector<std::string>{"shared"});
}

// ---- issue 18: user strings in files, the files urtrace reads, the run directory's hashes ------

TEST(CommentText, NoLineBreakOfAnyReaderAndOnlyAsciiReachesTheFile) {
  // LF, CR, YAML 1.1's NEL (U+0085) and line/paragraph separators (U+2028, U+2029), a C1 CSI
  const std::string raw =
      "a\nb\rc\xc2\x85"
      "d\xe2\x80\xa8"
      "e\xe2\x80\xa9"
      "f\xc2\x9bg\x1b[0m";
  const std::string c = comment_text(raw);
  EXPECT_EQ(c, "a\\nb\\rc\\u0085d\\xe2\\x80\\xa8e\\xe2\\x80\\xa9f\\u009bg\\x1b[0m");
  for (unsigned char ch : c) {
    EXPECT_GE(ch, 0x20);
    EXPECT_LT(ch, 0x7f);
  }
  // printable() keeps UTF-8 text for the terminal, but not its C1 controls
  EXPECT_EQ(printable("K\xc3\xb6ln \xc2\x9b"
                      "31m"),
            "K\xc3\xb6ln \\u009b31m");
}

TEST(ReadFile, RefusesWhatIsNotARegularFileWithoutBlockingAndBoundsTheSize) {
  const std::filesystem::path dir = testing::fresh_dir("read_file");
  std::filesystem::create_directories(dir);
  const std::filesystem::path fifo = dir / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  try {
    read_file(fifo);  // a FIFO no one writes to: must not wait
    FAIL() << "a FIFO was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("it is a FIFO, not a regular file"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(read_file(dir), Error);
  EXPECT_THROW(read_file("/dev/zero"), Error);
  testing::write_temp("read_file_ten", "0123456789");
  EXPECT_EQ(read_file(testing::scratch_dir() / "read_file_ten"), "0123456789");
  try {
    read_file(testing::scratch_dir() / "read_file_ten", 9);
    FAIL() << "a file above the bound was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("10 bytes, more than the 9 urtrace reads"),
              std::string::npos)
        << e.what();
  }
}

TEST(TemporaryName, IsUrtracesOwnMarkerOnly) {
  EXPECT_TRUE(is_temporary_name(".log.csv.urtrace-tmp-a1B2c3"));
  EXPECT_FALSE(is_temporary_name(".log.csv.tmp-a1b2c3"));         // another program's
  EXPECT_FALSE(is_temporary_name(".log.csv.urtrace-tmp-a1b2c"));  // five characters
  EXPECT_FALSE(is_temporary_name(".log.csv.urtrace-tmp-a1b2c!"));
  EXPECT_FALSE(is_temporary_name("log.csv.urtrace-tmp-a1b2c3"));  // not hidden
}

/// The message of the Error that `read` throws, or "no error".
template <class Read>
std::string message(Read&& read) {
  try {
    read();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(JsonFields, NameTheFileAndTheFieldAndNeverConvertAnIntegerOutOfRange) {
  const auto doc = nlohmann::json::parse(
      R"({"a": {"n": 1e300, "s": "x", "i": 12, "u": 18446744073709551615, "f": 1.5}})");
  EXPECT_EQ(json_integer(doc, "/a/i", "s.json", 0, 100), 12);
  EXPECT_EQ(message([&] { json_integer(doc, "/a/n", "s.json", 0, 100); }),
            "s.json: /a/n: expected an integer in [0, 100], got the number 1e+300");
  EXPECT_EQ(message([&] { json_integer(doc, "/a/u", "s.json", 0, 100); }),
            "s.json: /a/u: 18446744073709551615 is outside [0, 100]");
  EXPECT_EQ(message([&] { json_integer(doc, "/a/f", "s.json", 0, 100); }),
            "s.json: /a/f: expected an integer in [0, 100], got the number 1.5");
  EXPECT_EQ(message([&] { json_string(doc, "/a/i", "s.json"); }),
            "s.json: /a/i: expected a string, got the integer 12");
  EXPECT_EQ(message([&] { json_number(doc, "/a/s", "s.json"); }),
            "s.json: /a/s: expected a finite number, got a string");
  EXPECT_EQ(message([&] { json_string(doc, "/b/c", "s.json"); }), "s.json: /b/c: missing");
  EXPECT_EQ(message([&] { json_string(doc, "/a/s/t", "s.json"); }),
            "s.json: /a/s/t: missing");  // through a string
}

TEST(WriteRunFiles, RecordsEveryFilesHashWhichTellsAnEditedFile) {
  const std::filesystem::path dir = testing::fresh_dir("run_files");
  write_run_files(dir, RunKind::Plan, {{"log.csv", "t_s\n0\n"}, {"path.csv", "x\n1\n"}},
                  {{"status", "ok"}});
  const auto summary = nlohmann::json::parse(read_file(dir / "summary.json"));
  EXPECT_EQ(summary["files_fnv1a64"]["log.csv"], text_fnv1a64("t_s\n0\n"));
  EXPECT_EQ(summary["kind"], "plan");
  EXPECT_EQ(recorded_run_kind(summary, "s.json"), RunKind::Plan);
  // FNV-1a 64 of "a", from the algorithm's published test vectors
  EXPECT_EQ(text_fnv1a64("a"), "af63dc4c8601ec8c");
  EXPECT_EQ(text_fnv1a64(""), "cbf29ce484222325");
  EXPECT_NO_THROW(check_run_file(dir, summary, "log.csv", "t_s\n0\n"));
  EXPECT_THROW(check_run_file(dir, summary, "log.csv", "t_s\n1\n"), Error);
  EXPECT_THROW(check_run_file(dir, summary, "other.csv", ""), Error);  // none recorded
}

// every kind's name reads back as that kind; a summary without one, or with a name or a type
// urtrace does not know (in another case too), is refused naming the file and the field
TEST(RunKinds, ReadBackAsWrittenAndRefuseWhatTheyDoNotKnow) {
  for (RunKind k : kRunKinds)
    EXPECT_EQ(recorded_run_kind({{"kind", to_string(k)}}, "s.json"), k) << to_string(k);
  EXPECT_EQ(message([] {
              recorded_run_kind({{"status", "ok"}}, "old/summary.json");
            }),
            "old/summary.json: records no run kind (`kind`): written before urtrace recorded "
            "run kinds, or not by urtrace; re-run the command that wrote it");
  EXPECT_EQ(message([] {
              recorded_run_kind({{"kind", "Track"}}, "s.json");
            }),
            "s.json: /kind: expected one of track, tune, plan, step, paper-study, export, got "
            "'Track'");
  EXPECT_NE(message([] {
              recorded_run_kind({{"kind", 3}}, "s.json");
            }).find("got 3"),
            std::string::npos);
  EXPECT_NE(message([] {
              recorded_run_kind({{"kind", "plan\n\x1b[2J"}}, "s.json");
            }).find("got 'plan\\n\\x1b[2J'"),
            std::string::npos);
}

TEST(WriteRunFiles, AFailureWhileWritingLeavesNoSummary) {
  const std::filesystem::path dir = testing::fresh_dir("run_files_fail");
  std::filesystem::create_directories(dir / "log.csv" / "inside");  // the rename onto it fails
  std::ofstream(dir / "summary.json") << "{\"status\": \"an older run\"}";
  EXPECT_THROW(write_run_files(dir, RunKind::Track, {{"log.csv", "t_s\n"}}, {{"status", "ok"}}),
               Error);
  EXPECT_FALSE(std::filesystem::exists(dir / "summary.json"));
  for (const auto& e : std::filesystem::directory_iterator(dir))
    EXPECT_FALSE(is_temporary_name(e.path().filename().string())) << e.path();
}

}  // namespace
}  // namespace urtrace
