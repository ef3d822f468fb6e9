#pragma once
// A test-scope guard that fails the current test if MuJoCo warned during it, as MuJoCo's own test
// fixture does (test/fixture.h): a warning means the engine met a state it had to correct (a bad
// qacc, a full contact buffer, an unstable simulation), which a passing test must not hide.
//
// MuJoCo 2.2.2 counts every warning in its mjData (d->warning[i].number, mjNWARNING kinds) and
// reports the first of each kind per mjData through the global mju_user_warning. The guard
// watches both: the counters of an mjData the test owns, and the callback for the mjData that
// library calls make internally (prepare_track, run_track, make_step_reference).

#include <atomic>
#include <mutex>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include "urtrace/robot/mjcf.hpp"

namespace urtrace::testing {
namespace mujoco_guard_detail {

struct WarningLog {
  std::atomic<long> count{0};
  std::mutex mutex;
  std::string last;
};

inline WarningLog& warning_log() {
  static WarningLog log;
  return log;
}

// MuJoCo's callback: counts and keeps the last message (rollouts may run on several threads)
inline void count_warning(const char* message) {
  WarningLog& log = warning_log();
  {
    const std::lock_guard<std::mutex> lock(log.mutex);
    log.last = message ? message : "";
  }
  log.count.fetch_add(1);
}

// Installs count_warning once per process. urtrace's load_mjcf sets a silent handler on its first
// call (so that MuJoCo writes no MUJOCO_LOG.TXT); that call is made first, so it cannot replace
// the counter later.
inline void install_counter() {
  static std::once_flag once;
  std::call_once(once, [] {
    (void)load_mjcf("<mujoco/>");
    mju_user_warning = count_warning;
  });
}

}  // namespace mujoco_guard_detail

/// Fails the current test (non-fatally, at the end of the guard's scope) if MuJoCo warned while
/// the guard lived. Declare it after the mjData it watches, so that it is checked first.
class MujocoWarningGuard {
 public:
  /// Watches MuJoCo's warning callback: the first warning of each kind of every mjData.
  MujocoWarningGuard() { start(); }
  /// Also watches every warning counted in `data` (an mjData the test owns).
  explicit MujocoWarningGuard(const mjData& data) : data_(&data) { start(); }
  MujocoWarningGuard(const MujocoWarningGuard&) = delete;
  MujocoWarningGuard& operator=(const MujocoWarningGuard&) = delete;
  ~MujocoWarningGuard() {
    const std::string why = warnings();
    if (!why.empty()) ADD_FAILURE() << why;
  }

  /// What MuJoCo warned since the guard was made, or "" if nothing.
  std::string warnings() const {
    namespace g = mujoco_guard_detail;
    std::ostringstream out;
    if (mju_user_warning != g::count_warning)
      out << "MuJoCo's warning handler was replaced while the guard watched it; ";
    const long calls = g::warning_log().count.load() - callbacks_;
    if (calls > 0) {
      const std::lock_guard<std::mutex> lock(g::warning_log().mutex);
      out << "MuJoCo warned " << calls << " time(s) (first of a kind per mjData), the last: '"
          << g::warning_log().last << "'; ";
    }
    if (data_) {
      for (int i = 0; i < mjNWARNING; ++i) {
        // (a reset zeroes the counters: a warning after one reaches the callback above)
        const int now = data_->warning[i].number;
        if (now > numbers_[i])
          out << "mjData warning " << i << " ('" << mju_warningText(i, data_->warning[i].lastinfo)
              << "') counted " << now << " time(s), " << numbers_[i] << " when the guard started; ";
      }
    }
    return out.str();
  }

 private:
  void start() {
    mujoco_guard_detail::install_counter();
    callbacks_ = mujoco_guard_detail::warning_log().count.load();
    if (data_)
      for (int i = 0; i < mjNWARNING; ++i) numbers_[i] = data_->warning[i].number;
  }

  const mjData* data_ = nullptr;
  long callbacks_ = 0;
  int numbers_[mjNWARNING] = {};
};

}  // namespace urtrace::testing
