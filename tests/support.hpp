#pragma once
// Shared helpers of the test suite.

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <system_error>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include "urtrace/robot/robot_model.hpp"

namespace urtrace::testing {

/// A uniformly random configuration in [-π, π]^6 from `rng`.
inline Joints random_joints(std::mt19937_64& rng, double range = 3.141592653589793) {
  std::uniform_real_distribution<double> u(-range, range);
  Joints q;
  for (int j = 0; j < 6; ++j) q[j] = u(rng);
  return q;
}

/// Output and exit code of one run of the urtrace CLI.
struct CliRun {
  int exit_code = -1;
  std::string out;  ///< stdout and stderr together
};

/// Runs `urtrace ARGS` (ARGS is shell-quoted by the caller).
inline CliRun run_cli(const std::string& args) {
  CliRun r;
  const std::string cmd = std::string(URTRACE_CLI) + " " + args + " 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  std::size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int status = ::pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// This test process's own directory under the test's temporary directory, removed at exit: tests
/// that ctest runs in parallel (and other checkouts' suites) never share a file name in /tmp.
inline const std::filesystem::path& scratch_dir() {
  struct Dir {
    std::filesystem::path path = std::filesystem::path(::testing::TempDir()) /
                                 ("urtrace-test-" + std::to_string(::getpid()));
    Dir() { std::filesystem::create_directories(path); }
    ~Dir() {
      std::error_code ignore;
      std::filesystem::remove_all(path, ignore);
    }
  };
  static const Dir dir;
  return dir.path;
}

/// An empty (removed) directory in the scratch directory.
inline std::filesystem::path fresh_dir(const std::string& name) {
  const std::filesystem::path d = scratch_dir() / ("urtrace_" + name);
  std::filesystem::remove_all(d);
  return d;
}

/// Writes `text` to a file of that name in the scratch directory.
inline std::filesystem::path write_temp(const std::string& name, const std::string& text) {
  const std::filesystem::path p = scratch_dir() / name;
  std::ofstream(p) << text;
  return p;
}

inline nlohmann::json read_json(const std::filesystem::path& p) {
  return nlohmann::json::parse(std::ifstream(p));
}

}  // namespace urtrace::testing
