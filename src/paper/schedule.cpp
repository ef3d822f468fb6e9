// `urtrace paper`: the study directory (what earlier runs into it recorded), the running of one
// part into its run directory, and the schedule that runs the parts side by side; then the
// study's timing and the tables (tables.cpp).

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <map>
#include <mutex>
#include <set>
#include <system_error>
#include <thread>

#include <sys/resource.h>
#include <unistd.h>

#include "internal.hpp"
#include "urtrace/error.hpp"
#include "urtrace/io/format.hpp"
#include "urtrace/metrics/statistics.hpp"
#include "urtrace/paper/study.hpp"
#include "urtrace/scenario/track.hpp"
#include "urtrace/sim/rollout.hpp"
#include "urtrace/tune/problem.hpp"

namespace urtrace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;
using paper::Part;
using paper::PartRun;
using tune::thread_cpu_seconds;

PaperBudget PaperRequest::budget() const {
  if (budget_override) return *budget_override;
  PaperBudget b;
  if (quick) {
    b.np = 8, b.generations = 4;
    b.apf_np = 8, b.apf_generations = 4;
    b.random_scenes = 4;
    b.step_duration_s = 2.0;
    b.step_targets = 2, b.obstacle_placements = 2;
  }
  return b;
}

void PaperRequest::validate() const {
  if (seeds < 1 || seeds > 50)
    throw_bad_setting("seeds", "seeds: between 1 and 50 seeds, got " + std::to_string(seeds));
  if (cores < 0 || cores > tune::kMaxThreads)
    throw_bad_setting("cores", "cores: between 1 and " + std::to_string(tune::kMaxThreads) +
                                   " (0: every core), got " + std::to_string(cores));
  if (out.empty()) throw_bad_setting("out", "out: the study needs a directory");
}

namespace {

// ---- clocks and the bare mj_step ------------------------------------------------------------

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// The floor's bare mj_step: the torques of a rollout of the 2.5 s line replayed through a bare
// mj_step loop (as bench_rollout does), in the thread's CPU time (a core another process holds
// for a while does not inflate it). Probed at the start and again before every part, on the
// worker's thread while the other workers run theirs, so the floor sees the machine as the parts
// saw it (two rollouts at once each run slower than one alone); the floor takes the median.
class BareStepProbe {
 public:
  BareStepProbe()
      : scenario_(load_scenario("paper-linear")),
        prepared_(prepare_track(scenario_, ControllerKind::Pdc)) {
    const TrackRun run =
        run_track(prepared_, scenario_, scenario_gains(scenario_, ControllerKind::Pdc), true);
    for (int r = 0; r < run.log.rows; ++r) torques_.push_back(run.log.joints(r, LogColumn::Tau));
  }

  /// A worker's own data to probe with (kept, so that a probe finds its memory mapped).
  MjDataPtr make_probe_data() const { return make_data(*prepared_.model); }

  /// Seconds of one bare mj_step over `steps` replayed steps (at most the rollout's less the
  /// warm-up), after kWarmUp untimed ones.
  double measure(mjData& data, int steps) const {
    const mjModel& m = *prepared_.model;
    mj_resetData(&m, &data);
    for (int j = 0; j < 6; ++j) data.qpos[j] = prepared_.reference.q.front()[j];
    mj_forward(&m, &data);
    const int n = std::min<int>(steps, int(torques_.size()) - kWarmUp);
    const auto step = [&](int r) {
      for (int j = 0; j < 6; ++j) data.ctrl[j] = torques_[std::size_t(r)][j];
      mj_step(&m, &data);
    };
    for (int r = 0; r < kWarmUp; ++r) step(r);
    const double t0 = thread_cpu_seconds();
    for (int r = kWarmUp; r < kWarmUp + n; ++r) step(r);
    return (thread_cpu_seconds() - t0) / n;
  }

  int steps() const { return int(torques_.size()); }

 private:
  static constexpr int kWarmUp = 100;
  Scenario scenario_;
  TrackingModel prepared_;
  std::vector<Joints> torques_;
};

// ---- the study directory --------------------------------------------------------------------

// a file of the study directory that an earlier run wrote, read back on --resume
json read_study_file(const fs::path& file, const char* what) {
  try {
    json j = json::parse(read_file(file));
    if (!j.is_object()) throw_bad_input(file.string() + ": " + what + " is not a JSON object");
    return j;
  } catch (const json::exception& e) {
    throw_bad_input(file.string() + ": " + what + " is not valid JSON (" + e.what() +
                    "): remove it, or run the study into another directory");
  }
}

json budget_json(const PaperBudget& b) {
  return {{"np", b.np},
          {"generations", b.generations},
          {"apf_np", b.apf_np},
          {"apf_generations", b.apf_generations},
          {"random_scenes", b.random_scenes},
          {"step_duration_s", b.step_duration_s}};
}

// Refuses a directory that holds a study's parts unless resuming, and a resume with other
// budgets than the parts were run with; then records the budgets.
void open_study_directory(const PaperRequest& request, const json& budgets) {
  const fs::path root = request.out;
  const fs::path parts_dir = root / "parts";
  if (!request.resume && fs::exists(parts_dir) && !fs::is_empty(parts_dir))
    throw_bad_setting("out", "out: " + root.string() +
                                 " holds a study's parts already: continue it with --resume or "
                                 "choose another directory");
  const fs::path settings_file = root / "study-settings.json";
  if (request.resume && fs::exists(settings_file)) {
    const json old = read_study_file(settings_file, "the study's settings");
    if (old.value("budgets", json()) != budgets)
      throw_bad_setting("resume", "resume: " + root.string() + " was run with the budgets " +
                                      old.value("budgets", json()).dump() + ", not " +
                                      budgets.dump() + " (--quick or not must match)");
  }
}

// the earlier runs into the directory (study-runs.json), read before anything runs: this run's
// figures join them
json earlier_runs(const PaperRequest& request) {
  const fs::path runs_file = request.out / "study-runs.json";
  if (!request.resume || !fs::exists(runs_file)) return json::array();
  const json old = read_study_file(runs_file, "the study's runs");
  if (!old.contains("runs") || !old["runs"].is_array())
    throw_bad_input(runs_file.string() +
                    ": the study's runs lack their 'runs' array: remove the file, or run the "
                    "study into another directory");
  return old["runs"];
}

// ---- one part -------------------------------------------------------------------------------

// Runs `p` into its run directory on this thread; returns its record (part.json, written), or
// null if it was interrupted (then part-progress.json holds what its attempts spent so far: a
// tuning resumed from its checkpoint counts them too; a SIGKILLed attempt leaves none).
json run_part(const Part& p, const PaperRequest& request, PartRun& pr, const fs::path& dir) {
  const auto start = Clock::now();
  // a part runs on this thread alone (its tuning with one thread), so the thread's CPU time and
  // rollout steps are the part's
  const double cpu_start = thread_cpu_seconds();
  const long long steps_start = rollout_steps_done_on_this_thread();
  // and what other ranks computed for its tuning (paper --mpi)
  const tune::RemoteWork helped_start = tune::remote_work_on_this_thread();
  ensure_directory(dir);
  const fs::path progress = dir / "part-progress.json";
  json spent = {{"seconds", 0.0}, {"cpu_s", 0.0}, {"rollout_steps", 0}, {"attempts", 0}};
  if (request.resume && fs::exists(progress))
    spent = read_study_file(progress, "an interrupted part's progress");
  json extra = p.run(dir, request.out, pr);
  const tune::RemoteWork helped = tune::remote_work_on_this_thread() - helped_start;
  const auto total = [&](const char* key, auto now) {
    return json(spent.value(key, decltype(now)(0)) + now);
  };
  json attempt = {
      {"seconds", total("seconds", std::chrono::duration<double>(Clock::now() - start).count())},
      {"cpu_s", total("cpu_s", thread_cpu_seconds() - cpu_start + helped.cpu_s)},
      {"rollout_steps",
       total("rollout_steps", rollout_steps_done_on_this_thread() - steps_start + helped.work)},
      {"attempts", total("attempts", 1)}};
  if (helped.items > 0 || spent.contains("helped")) {
    // the share other ranks computed, counted in the figures above too
    const json before = spent.value("helped", json::object());
    attempt["helped"] = {{"evaluations", before.value("evaluations", 0LL) + helped.items},
                         {"rollout_steps", before.value("rollout_steps", 0LL) + helped.work},
                         {"cpu_s", before.value("cpu_s", 0.0) + helped.cpu_s}};
  }
  if (pr.interrupted) {
    write_file_atomic(progress, attempt.dump(2) + "\n");
    return nullptr;
  }
  json record = {{"name", p.name},
                 {"kind", to_string(p.kind)},
                 {"dir", "parts/" + p.name},
                 {"command", p.command},
                 {"seconds", attempt["seconds"]},
                 {"cpu_s", attempt["cpu_s"]},
                 {"rollout_steps", attempt["rollout_steps"]},
                 {"attempts", attempt["attempts"]},
                 {"depends_on", p.deps},
                 {"extra", extra}};
  if (attempt.contains("helped")) record["helped"] = attempt["helped"];
  write_file_atomic(dir / "part.json", record.dump(2) + "\n");
  std::error_code ec;
  fs::remove(progress, ec);
  return record;
}

// ---- parts on other MPI ranks ------------------------------------------------------------------

// rank 0 → a rank: run a part ({"part", "tag_base"}: its team's, 0 for none), help one
// ({"part", "leader", "tag_base"}), or stop; the rank → rank 0: the part's record, why not, or
// that it was released from helping
enum StudyTag : int {
  kPartTag = 20,
  kRecordTag = 21,
  kFailedTag = 22,
  kStopTag = 23,
  kHelpTag = 24,
  kHelpedTag = 25
};

// The team tag base of the study's part `index`: each part's team has 4 tags of its own. 0 (none)
// past the MPI's tag bound.
int team_tag_base(const tune::MpiWorld& world, std::size_t index) {
  const long base = tune::kMinTeamTagBase + 4 * long(index);
  return base <= tune::max_team_tag_base(world) ? int(base) : 0;
}

const Part& find_part(const std::vector<Part>& parts, const std::string& name) {
  const auto it =
      std::find_if(parts.begin(), parts.end(), [&](const Part& p) { return p.name == name; });
  if (it == parts.end()) throw Error(ErrorKind::Internal, "no part '" + name + "' here");
  return *it;
}

// This rank shares the batches of part `name`'s tuning, which rank `leader` runs with the team of
// `tag_base`, until rank 0 releases it. Its leader waits for its values: an error ends the job,
// naming the rank and the part.
void help_part(const PaperRequest& request, const std::vector<Part>& parts, const std::string& name,
               int leader, int tag_base) {
  const tune::MpiWorld& world = *request.mpi;
  try {
    PartRun pr;
    pr.team = tune::MpiTeam(world, leader, tag_base);
    const Part& p = find_part(parts, name);
    p.run(request.out / "parts" / p.name, request.out, pr);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "urtrace: paper --mpi: rank %d, helping part %s: %s\n", world.rank(),
                 name.c_str(), printable(e.what()).c_str());
    world.abort(4);
  }
}

// A rank other than 0: the parts rank 0 names, each into its run directory under the study's (a
// file system every rank shares: a part reads its scenario and the parts it depends on from
// there), its record sent back; or the evaluations of another rank's tuning part, until rank 0
// releases it; until rank 0 says stop.
void serve_parts(const PaperRequest& request, const std::vector<Part>& parts) {
  const tune::MpiWorld& world = *request.mpi;
  while (true) {
    const tune::ByteMessage m = tune::receive_bytes(world, 0, {kPartTag, kHelpTag, kStopTag});
    if (m.tag == kStopTag) return;
    const json what = json::parse(m.bytes);
    const std::string name = what.at("part").get<std::string>();
    PartRun pr;  // no stop: rank 0 stops by naming no more parts
    if (m.tag == kHelpTag) {
      help_part(request, parts, name, what.at("leader").get<int>(), what.at("tag_base").get<int>());
      tune::send_bytes(world, 0, kHelpedTag, "");
      continue;
    }
    try {
      const Part& p = find_part(parts, name);
      if (const int base = what.at("tag_base").get<int>())
        pr.team = tune::MpiTeam(world, world.rank(), base);
      const json record = run_part(p, request, pr, request.out / "parts" / p.name);
      tune::send_bytes(world, 0, kRecordTag, record.dump());
    } catch (const std::exception& e) {
      tune::send_bytes(world, 0, kFailedTag,
                       "rank " + std::to_string(world.rank()) + ", part " + name + ": " + e.what());
    }
  }
}

// rank 0: part `p` run on rank `r`, leading the team of `tag_base` (0: none); its record
json run_remote(const Part& p, const PaperRequest& request, int r, int tag_base) {
  tune::send_bytes(*request.mpi, r, kPartTag,
                   json{{"part", p.name}, {"tag_base", tag_base}}.dump());
  const tune::ByteMessage m = tune::receive_bytes(*request.mpi, r, {kRecordTag, kFailedTag});
  if (m.tag == kFailedTag) throw Error(ErrorKind::Internal, "paper --mpi: " + m.bytes);
  return json::parse(m.bytes);
}

// ---- the schedule ---------------------------------------------------------------------------

// The parts run by `cores` workers, longest first among the ready ones (their dependencies done);
// finished parts (part.json, on resume) are skipped. The bare mj_step is probed before each part
// on the worker's thread. Under MPI every other rank is a worker too; one that finds no part
// ready while tunings run is lent to the tuning that has most left per rank on it, whose batches
// it then shares (its team: PartRun::team) until that part ends and rank 0 releases it.
class Schedule {
 public:
  Schedule(const PaperRequest& request, const std::vector<Part>& parts, const BareStepProbe& probe)
      : request_(request), parts_(parts), probe_(probe) {}

  /// Reads the finished parts' records (on resume); returns how many.
  int skip_finished() {
    int skipped = 0;
    for (const Part& p : parts_) {
      const fs::path marker = request_.out / "parts" / p.name / "part.json";
      if (request_.resume && fs::exists(marker)) {
        records_[p.name] = read_study_file(marker, "a finished part's record");
        done_.insert(p.name), started_.insert(p.name);
        ++skipped;
      }
    }
    for (const Part& p : parts_) {
      total_cost_ += p.cost;
      if (done_.count(p.name)) done_cost_ += p.cost;
    }
    skipped_cost_ = done_cost_;
    return skipped;
  }

  /// Runs the unfinished parts on at most `cores` workers, and one on each other MPI rank of the
  /// request's; rethrows nothing (see failure()).
  void run(int cores, std::vector<double>& bare_probes) {
    bare_probes_ = &bare_probes;
    t0_ = Clock::now();
    // no more workers than parts to run; a worker the system refuses ends the study cleanly
    const int remote = request_.mpi ? request_.mpi->size() - 1 : 0;
    const int workers = std::max(1, std::min(cores, int(parts_.size() - done_.size())));
    std::vector<std::thread> pool;
    try {
      for (int r = 1; r <= remote; ++r) pool.emplace_back([this, r] { work(r); });
      for (int i = 0; i < workers; ++i) pool.emplace_back([this] { work(0); });
    } catch (const std::system_error& e) {
      {
        const std::lock_guard<std::mutex> g(mutex_);
        failure_ = std::make_exception_ptr(
            Error(ErrorKind::BadInput,
                  "cores: the system started only " + std::to_string(pool.size()) + " of " +
                      std::to_string(workers) + " workers (" + e.what() + "): ask for fewer",
                  "cores"));
      }
      changed_.notify_all();
    }
    for (auto& t : pool) t.join();
  }

  bool stopped() const { return request_.stop && request_.stop->load(); }
  bool complete() const {
    return !failure_ && !interrupted_ && !stopped() && done_.size() == parts_.size();
  }
  std::exception_ptr failure() const { return failure_; }
  int parts_run() const { return parts_run_; }
  /// How often a rank was lent to another's tuning.
  int ranks_lent() const { return ranks_lent_; }
  /// The CPU time and rollout steps other ranks spent: the parts they ran, and their share of
  /// this process's parts (this process counts its own).
  double remote_cpu_s() const { return remote_cpu_s_; }
  long long remote_rollout_steps() const { return remote_steps_; }
  /// Every part's record, in the study's order.
  std::vector<json> ordered_records() const {
    std::vector<json> ordered;
    for (const Part& p : parts_) ordered.push_back(records_.at(p.name));
    return ordered;
  }

 private:
  // the fraction of the study done (by cost) and the time left, to on_progress; under the mutex
  void report(const std::string& part) {
    if (!request_.on_progress) return;
    double now = done_cost_;
    for (const auto& [name, f] : running_)
      now += find_part(parts_, name).cost * std::clamp(f, 0.0, 1.0);
    const double fraction = total_cost_ > 0 ? now / total_cost_ : 1;
    const double elapsed = std::chrono::duration<double>(Clock::now() - t0_).count();
    const double progress_here = now - skipped_cost_;
    const double left = progress_here > 0 ? elapsed * (total_cost_ - now) / progress_here : NAN;
    request_.on_progress(part, fraction, left);
  }

  // the longest ready part not started, or null; `pending`: whether any is not started
  const Part* next_ready(bool& pending) const {
    const Part* next = nullptr;
    pending = false;
    for (const Part& p : parts_) {
      if (started_.count(p.name)) continue;
      pending = true;
      const bool ready = std::all_of(p.deps.begin(), p.deps.end(),
                                     [&](const std::string& d) { return done_.count(d) > 0; });
      if (ready && (!next || p.cost > next->cost)) next = &p;
    }
    return next;
  }

  // a worker: rank 0's own (remote 0) or the one that hands parts to MPI rank `remote`
  void work(int remote) {
    const MjDataPtr probe_data = probe_.make_probe_data();
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      bool pending = false;
      const Part* next = next_ready(pending);
      if (stopped() || failure_ || interrupted_) return;
      if (!next) {
        // no part ready: this worker's rank helps a running tuning meanwhile
        if (request_.mpi && help(remote, lock)) continue;
        // waiting for a dependency; give up if nothing runs that could satisfy it
        if (!pending || running_.empty()) return;
        changed_.wait(lock);
        continue;
      }
      const Part& p = *next;
      started_.insert(p.name);
      running_[p.name] = 0;
      PartRun pr;
      pr.stop = request_.stop;
      pr.progress = [this, name = p.name](double f) {
        const std::lock_guard<std::mutex> g(mutex_);
        running_[name] = f;
        report(name);
      };
      // a tuning under MPI leads a team that idle ranks may join
      const int tag_base = request_.mpi && p.batch > 1
                               ? team_tag_base(*request_.mpi, std::size_t(&p - parts_.data()))
                               : 0;
      if (tag_base) {
        const tune::MpiTeam team(*request_.mpi, remote, tag_base);
        teams_.emplace(p.name, Team{team, {}});
        if (!remote) pr.team = team;
        changed_.notify_all();  // a waiting worker may help it
      }
      report(p.name);
      lock.unlock();
      if (remote == 0) {
        // 1 000 bare steps (2 ms) before each part: the floor's bare mj_step over the run
        const double bare = probe_.measure(*probe_data, 1000);
        const std::lock_guard<std::mutex> g(mutex_);
        bare_probes_->push_back(bare);
      }
      json record;
      std::exception_ptr error;
      try {
        record = remote ? run_remote(p, request_, remote, tag_base)
                        : run_part(p, request_, pr, request_.out / "parts" / p.name);
      } catch (...) {
        error = std::current_exception();
      }
      lock.lock();
      running_.erase(p.name);
      release_helpers(p.name);
      if (error) {
        failure_ = error;
      } else if (pr.interrupted) {
        interrupted_ = true;
      } else {
        done_.insert(p.name);
        done_cost_ += p.cost;
        records_[p.name] = record;
        ++parts_run_;
        if (remote) {
          remote_cpu_s_ += record.value("cpu_s", 0.0);
          remote_steps_ += record.value("rollout_steps", 0LL);
        } else if (record.contains("helped")) {
          remote_cpu_s_ += record["helped"].value("cpu_s", 0.0);
          remote_steps_ += record["helped"].value("rollout_steps", 0LL);
        }
        report(p.name);
      }
      changed_.notify_all();
    }
  }

  // MPI rank `r` (0: this worker's thread), idle, lent to the running tuning with most estimated
  // work left per rank on it (another rank's, as long as its batches have items for one more
  // rank), until that part ends; false if none could use it. Called and returns under the lock.
  bool help(int r, std::unique_lock<std::mutex>& lock) {
    std::string best;
    double most = 0;
    for (const auto& [name, team] : teams_) {
      const Part& p = find_part(parts_, name);
      if (team.team.leader == r || team.helpers.count(r) || int(team.helpers.size()) + 1 >= p.batch)
        continue;
      const double left =
          p.cost * (1 - std::clamp(running_[name], 0.0, 1.0)) / double(1 + team.helpers.size());
      if (left > most) most = left, best = name;
    }
    if (best.empty()) return false;
    Team& team = teams_.at(best);
    team.helpers.insert(r);
    const tune::MpiTeam lent = team.team;
    lock.unlock();
    if (r) {
      const json help = {{"part", best}, {"leader", lent.leader}, {"tag_base", lent.tag_base}};
      tune::send_bytes(*request_.mpi, r, kHelpTag, help.dump());
      tune::receive_bytes(*request_.mpi, r, {kHelpedTag});  // once released
      lock.lock();
    } else {
      // this process counts its own rollouts, which the leader's record counts too
      const double cpu_start = thread_cpu_seconds();
      const long long steps_start = rollout_steps_done_on_this_thread();
      help_part(request_, parts_, best, lent.leader, lent.tag_base);
      lock.lock();
      // released once the part's fate was known: a failed part's record never came
      if (done_.count(best)) {
        remote_cpu_s_ -= thread_cpu_seconds() - cpu_start;
        remote_steps_ -= rollout_steps_done_on_this_thread() - steps_start;
      }
    }
    ++ranks_lent_;
    return true;
  }

  // the helpers of part `name`, which has ended, released; under the lock
  void release_helpers(const std::string& name) {
    const auto it = teams_.find(name);
    if (it == teams_.end()) return;
    for (const int h : it->second.helpers) tune::release_helper(it->second.team, h);
    teams_.erase(it);
  }

  // a running tuning's team under MPI (the rank that leads it, its tags), the ranks lent to it
  struct Team {
    tune::MpiTeam team;
    std::set<int> helpers;
  };

  const PaperRequest& request_;
  const std::vector<Part>& parts_;
  const BareStepProbe& probe_;
  std::map<std::string, Team> teams_;
  int ranks_lent_ = 0;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::set<std::string> done_, started_;
  std::map<std::string, double> running_;  // part → fraction done
  std::map<std::string, json> records_;
  double total_cost_ = 0, done_cost_ = 0, skipped_cost_ = 0;
  bool interrupted_ = false;
  std::exception_ptr failure_;
  int parts_run_ = 0;
  double remote_cpu_s_ = 0;
  long long remote_steps_ = 0;
  std::vector<double>* bare_probes_ = nullptr;  // under the mutex once the workers run
  Clock::time_point t0_;
};

// ---- the study's time -----------------------------------------------------------------------

// this run's figures together with the earlier runs' (a resumed study is timed whole)
paper::StudyTiming study_timing(const json& runs, const json& this_run, int cores) {
  paper::StudyTiming timing;
  for (const json& r : runs) {
    const double steps = r.value("rollout_steps", 0.0), bare = r.value("bare_step_s", 0.0);
    timing.wall_s += r.value("wall_s", 0.0);
    timing.cpu_s += r.value("cpu_s", 0.0);
    timing.rollout_steps += r.value("rollout_steps", 0LL);
    timing.floor_s += steps * bare / std::max(1, r.value("cores", 1));
    timing.bare_cpu_s += steps * bare;
    timing.core_seconds += r.value("wall_s", 0.0) * std::max(1, r.value("cores", 1));
  }
  timing.runs = int(runs.size());
  timing.this_run_wall_s = this_run["wall_s"].get<double>();
  timing.bare_step_s = this_run["bare_step_s"].get<double>();
  timing.bare_step_min_s = this_run["bare_step_min_s"].get<double>();
  timing.bare_step_max_s = this_run["bare_step_max_s"].get<double>();
  timing.bare_step_probes = this_run["bare_step_probes"].get<int>();
  timing.bare_step_alone_s = this_run["bare_step_alone_s"].get<double>();
  timing.cores = cores;
  timing.parts_run = this_run["parts_run"].get<int>();
  timing.parts_skipped = this_run["parts_skipped"].get<int>();
  return timing;
}

}  // namespace

PaperResult run_paper_study(const PaperRequest& request) {
  request.validate();
  if (request.mpi && request.mpi->rank() != 0) {
    // a worker rank: the parts rank 0 hands it; rank 0 owns the study directory
    serve_parts(request, paper::study_parts(request.seeds, request.budget()));
    PaperResult worker;
    worker.worker = true;
    return worker;
  }
  const PaperBudget budget = request.budget();
  const json budgets = budget_json(budget);
  open_study_directory(request, budgets);
  json runs = earlier_runs(request);
  ensure_directory(request.out);
  write_file_atomic(request.out / "study-settings.json", json{{"budgets", budgets}}.dump(2) + "\n");
  const std::vector<Part> parts = paper::study_parts(request.seeds, budget);
  const int cores =
      request.cores > 0 ? request.cores : std::max(1, int(std::thread::hardware_concurrency()));

  PaperResult result;
  result.parts_total = int(parts.size());
  const BareStepProbe probe;
  Schedule schedule(request, parts, probe);
  result.parts_skipped = schedule.skip_finished();
  std::vector<double> bare_probes;
  {
    const MjDataPtr data = probe.make_probe_data();
    for (int rep = 0; rep < 5; ++rep) bare_probes.push_back(probe.measure(*data, probe.steps()));
  }
  const double bare_at_start_s = median(bare_probes);  // alone: no part runs yet
  const long long steps_before = rollout_steps_done();
  const double cpu_before = cpu_seconds();
  const auto t0 = Clock::now();
  schedule.run(cores, bare_probes);
  if (request.mpi)
    for (int r = 1; r < request.mpi->size(); ++r) tune::send_bytes(*request.mpi, r, kStopTag, "");
  result.parts_run = schedule.parts_run();

  const bool complete = schedule.complete();
  const json this_run = {
      {"wall_s", std::chrono::duration<double>(Clock::now() - t0).count()},
      {"rollout_steps", rollout_steps_done() - steps_before + schedule.remote_rollout_steps()},
      {"bare_step_s", median(bare_probes)},
      {"bare_step_probes", bare_probes.size()},
      {"bare_step_alone_s", bare_at_start_s},
      {"bare_step_min_s", *std::min_element(bare_probes.begin(), bare_probes.end())},
      {"bare_step_max_s", *std::max_element(bare_probes.begin(), bare_probes.end())},
      {"cpu_s", cpu_seconds() - cpu_before + schedule.remote_cpu_s()},
      {"cores", cores + (request.mpi ? request.mpi->size() - 1 : 0)},
      {"parts_run", result.parts_run},
      {"parts_skipped", result.parts_skipped},
      {"ranks_lent", schedule.ranks_lent()},
      {"complete", complete}};
  runs.push_back(this_run);
  write_file_atomic(request.out / "study-runs.json", json{{"runs", runs}}.dump(2) + "\n");
  if (schedule.failure()) std::rethrow_exception(schedule.failure());
  if (!complete) {
    result.interrupted = true;
    return result;
  }
  result.study = paper::write_study(request.out, request, budget, schedule.ordered_records(),
                                    study_timing(runs, this_run, this_run["cores"].get<int>()));
  return result;
}

}  // namespace urtrace
