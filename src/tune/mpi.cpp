#include "urtrace/tune/mpi.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "urtrace/error.hpp"

#if URTRACE_HAVE_MPI
#include <mpi.h>
#endif

namespace urtrace::tune {

#if URTRACE_HAVE_MPI

namespace {

// rank 0 → worker: a chunk of items' payloads, or stop; worker → rank 0: hello, then each chunk's
// values
enum Tag : int { kHello = 1, kWork = 2, kValues = 3, kStop = 4 };

[[noreturn]] void mpi_failed(const char* what, int code) {
  char text[MPI_MAX_ERROR_STRING];
  int length = 0;
  MPI_Error_string(code, text, &length);
  throw Error(ErrorKind::Internal, std::string("mpi: ") + what + ": " + std::string(text, length));
}

void check(int code, const char* what) {
  if (code != MPI_SUCCESS) mpi_failed(what, code);
}

// the problem's value of one (candidate, part) item, as ThreadPoolEvaluator computes it: the
// payload is x, then the part
ItemCompute item_fitness(const Problem& problem, std::vector<std::unique_ptr<Workspace>>& scratch) {
  const int parts = std::max(1, problem.parts());
  const std::size_t dim = problem.dimension();
  return [&problem, &scratch, parts, dim](const double* x, double* out, int thread) {
    Workspace& w = *scratch[std::size_t(thread)];
    *out = sanitize_fitness(parts == 1 ? problem.fitness(x, w)
                                       : problem.part_fitness(x, int(x[dim]), w));
  };
}

std::vector<std::unique_ptr<Workspace>> workspaces(const Problem& problem, int threads) {
  std::vector<std::unique_ptr<Workspace>> w;
  for (int t = 0; t < threads; ++t) w.push_back(problem.make_workspace());
  return w;
}

ItemShape shape_of(const Problem& problem) {
  return {problem.dimension() + 1, 1, double(std::max(1, problem.parts()))};
}

void check_threads(int threads) {
  if (threads < 1 || threads > kMaxThreads)
    throw_bad_setting("threads", "threads must lie in [1, " + std::to_string(kMaxThreads) +
                                     "], got " + std::to_string(threads));
}

}  // namespace

bool mpi_built() {
  return true;
}

MpiWorld::MpiWorld() {
  int provided = 0;
  check(MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SERIALIZED, &provided), "MPI_Init_thread");
  if (provided < MPI_THREAD_SERIALIZED) {
    MPI_Finalize();  // the destructor of a world never made does not run
    throw Error(ErrorKind::Internal,
                "mpi: this MPI does not let threads call it one at a time (MPI_THREAD_SERIALIZED)");
  }
  MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  // read once, here: afterwards every call is under the lock
  void* bound = nullptr;
  int found = 0;
  MPI_Comm_get_attr(MPI_COMM_WORLD, MPI_TAG_UB, &bound, &found);
  if (found) tag_bound_ = *static_cast<int*>(bound);
}

MpiWorld::~MpiWorld() {
  MPI_Finalize();
}

void MpiWorld::abort(int code) const {
  MPI_Abort(MPI_COMM_WORLD, code);
  std::_Exit(code);
}

// ---- byte messages ---------------------------------------------------------------------------

void send_bytes(const MpiWorld& world, int to, int tag, const std::string& bytes) {
  if (bytes.size() > std::size_t(std::numeric_limits<int>::max()))
    throw Error(ErrorKind::Internal, "mpi: a message of more than 2 GB");
  const std::lock_guard guard(world.lock());
  check(MPI_Send(bytes.data(), int(bytes.size()), MPI_CHAR, to, tag, MPI_COMM_WORLD),
        "sending a message");
}

ByteMessage receive_bytes(const MpiWorld& world, int from, const std::vector<int>& tags) {
  const int source = from < 0 ? MPI_ANY_SOURCE : from;
  while (true) {
    {
      const std::lock_guard guard(world.lock());
      for (const int tag : tags) {
        int ready = 0;
        MPI_Status probe;
        check(MPI_Iprobe(source, tag, MPI_COMM_WORLD, &ready, &probe), "looking for a message");
        if (!ready) continue;
        int count = 0;
        MPI_Get_count(&probe, MPI_CHAR, &count);
        ByteMessage m;
        m.from = probe.MPI_SOURCE;
        m.tag = tag;
        m.bytes.resize(std::size_t(count));
        MPI_Status status;
        check(MPI_Recv(m.bytes.data(), count, MPI_CHAR, m.from, tag, MPI_COMM_WORLD, &status),
              "receiving a message");
        return m;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

// ---- the teams' messages ---------------------------------------------------------------------

MpiTeam::MpiTeam(const MpiWorld& w) : world(&w) {}

MpiTeam::MpiTeam(const MpiWorld& w, int leader_rank, int base)
    : world(&w), leader(leader_rank), tag_base(base), open(true) {
  if (base < kMinTeamTagBase || base > max_team_tag_base(w))
    throw Error(ErrorKind::Internal, "mpi: a team's tag base " + std::to_string(base) +
                                         " outside [" + std::to_string(kMinTeamTagBase) + ", " +
                                         std::to_string(max_team_tag_base(w)) + "]");
}

int max_team_tag_base(const MpiWorld& world) {
  return world.tag_bound() - kStop;
}

namespace {

thread_local RemoteWork remote_work;

// every values message ends with its chunk's work (the problem's units) and CPU seconds
constexpr std::size_t kAccounting = 2;

void send_doubles(const MpiTeam& team, int to, int tag, const double* data, std::size_t n) {
  const std::lock_guard guard(team.world->lock());
  check(MPI_Send(data, int(n), MPI_DOUBLE, to, team.tag_base + tag, MPI_COMM_WORLD),
        "sending to a rank");
}

// a message one of `sources` may send: rank (or MPI_ANY_SOURCE) and tag (less the team's base)
struct Source {
  int rank, tag;
};
struct Received {
  int which = -1;  // index into the sources; -1: none yet
  int from = -1;
};

// The next message from one of `sources`, in `buffer` (all the teams' messages are doubles);
// looked for and received under the world's lock. `wait`: until one comes (an open team looks
// every ~50 µs, leaving the lock to rank 0's other threads; the world's team, its only caller of
// MPI, looks again at once, as MPI_Probe would), else which = -1 if none is there.
Received receive_doubles(const MpiTeam& team, std::initializer_list<Source> sources,
                         std::vector<double>& buffer, bool wait) {
  while (true) {
    {
      const std::lock_guard guard(team.world->lock());
      int which = 0;
      for (const Source& source : sources) {
        int ready = 0;
        MPI_Status probe;
        check(MPI_Iprobe(source.rank, team.tag_base + source.tag, MPI_COMM_WORLD, &ready, &probe),
              "looking for a message");
        if (ready) {
          int count = 0;
          MPI_Get_count(&probe, MPI_DOUBLE, &count);
          buffer.resize(std::size_t(count));
          MPI_Status status;
          check(MPI_Recv(buffer.data(), count, MPI_DOUBLE, probe.MPI_SOURCE, probe.MPI_TAG,
                         MPI_COMM_WORLD, &status),
                "receiving a message");
          return {which, probe.MPI_SOURCE};
        }
        ++which;
      }
    }
    if (!wait) return {};
    if (team.open)
      std::this_thread::sleep_for(std::chrono::microseconds(50));
    else
      std::this_thread::yield();
  }
}

}  // namespace

void release_helper(const MpiTeam& team, int rank) {
  // not a blocking send: the helper may be another thread of this rank, waiting for the lock
  const std::lock_guard guard(team.world->lock());
  MPI_Request request;
  check(MPI_Isend(nullptr, 0, MPI_DOUBLE, rank, team.tag_base + kStop, MPI_COMM_WORLD, &request),
        "releasing a helper");
  MPI_Request_free(&request);
}

RemoteWork remote_work_on_this_thread() {
  return remote_work;
}

// ---- items spread over a team ------------------------------------------------------------------

struct ItemSpreader::State {
  struct Member {
    int rank = 0, threads = 1;
    std::vector<std::size_t> sent;  // the items of its chunk under way
    bool computed = false;          // some chunk of it came back
  };
  State(const MpiTeam& t, ItemShape s, int threads) : team(t), shape(s), own_threads(threads) {}
  MpiTeam team;
  ItemShape shape;
  int own_threads = 1;
  std::vector<Member> members;
  std::map<int, std::size_t> slot;  // rank → members[]

  // a member's hello: its threads and the shape of its items; "" or what does not match
  std::string admit(int rank, const std::vector<double>& hello) {
    if (hello.size() != 4) return "rank " + std::to_string(rank) + " said hello wrongly";
    const double* h = hello.data();
    if (std::size_t(h[1]) != shape.payload || std::size_t(h[2]) != shape.values ||
        h[3] != shape.check)
      return "rank " + std::to_string(rank) + " computes items of " +
             std::to_string(std::size_t(h[1])) + " + " + std::to_string(std::size_t(h[2])) +
             " numbers (check " + std::to_string(h[3]) + "), rank " + std::to_string(team.leader) +
             " of " + std::to_string(shape.payload) + " + " + std::to_string(shape.values) +
             " (check " + std::to_string(shape.check) +
             "): start every rank with the same command and files";
    slot[rank] = members.size();
    members.push_back({rank, std::max(1, int(h[0])), {}});
    return "";
  }
};

ItemSpreader::ItemSpreader(const MpiTeam& team, int threads, ItemShape shape)
    : state_(std::make_unique<State>(team, shape, threads)) {
  check_threads(threads);
  State& s = *state_;
  if (team.open) return;  // its members join as they come
  // every other rank of the world says hello
  std::string mismatch;
  std::vector<double> hello;
  for (int r = 0; r < team.world->size(); ++r) {
    if (r == team.leader) continue;
    receive_doubles(team, {{r, kHello}}, hello, true);
    const std::string wrong = s.admit(r, hello);
    if (!wrong.empty()) mismatch = wrong;
  }
  if (!mismatch.empty()) {
    s.members.clear();  // the workers are not told to stop: the job ends with the error
    throw Error(ErrorKind::BadInput, "mpi: " + mismatch, "mpi");
  }
}

ItemSpreader::~ItemSpreader() {
  const State& s = *state_;
  if (s.team.open) {
    // rank 0 releases an open team's members; the hellos of ranks that came too late are taken
    // here (one still under way stays unreceived: its rank is released all the same)
    std::vector<double> hello;
    while (receive_doubles(s.team, {{MPI_ANY_SOURCE, kHello}}, hello, false).which >= 0) {
    }
    return;
  }
  for (const State::Member& m : s.members) {
    const std::lock_guard guard(s.team.world->lock());
    MPI_Send(nullptr, 0, MPI_DOUBLE, m.rank, s.team.tag_base + kStop, MPI_COMM_WORLD);
  }
}

int ItemSpreader::threads() const {
  int n = state_->own_threads;
  for (const State::Member& m : state_->members) n += m.threads;
  return n;
}

int ItemSpreader::ranks() const {
  return 1 + int(std::count_if(state_->members.begin(), state_->members.end(),
                               [](const State::Member& m) { return m.computed; }));
}

// The leader's threads compute items as they claim them (one at a time, from the counter the
// members' chunks are claimed from too) while a dispatching thread hands the members their chunks
// and takes their values: a member whose chunk is done gets its next without waiting for a
// rollout of the leader's. The calling thread computes (its rollouts are counted as its own);
// what the members did is credited to it.
std::vector<double> ItemSpreader::run(std::size_t n,
                                      const std::function<void(std::size_t, double*)>& pack,
                                      const ItemCompute& compute) {
  State& s = *state_;
  const MpiTeam& team = s.team;
  const std::size_t payload = s.shape.payload, width = s.shape.values;
  std::vector<double> values(n * width, 0.0);
  std::atomic<std::size_t> next{0};  // items claimed
  std::mutex failure_mutex;
  std::exception_ptr failure;
  const auto fail = [&] {
    const std::lock_guard guard(failure_mutex);
    if (!failure) failure = std::current_exception();
    next = n;  // nothing more is claimed
  };

  // the dispatcher: every member's chunks, and an open team's new members
  RemoteWork done;
  const auto dispatch = [&] {
    int outstanding = 0;
    std::vector<double> buffer, message;
    const auto send_chunk = [&](State::Member& m) {
      const std::size_t first = next.fetch_add(std::size_t(m.threads));
      if (first >= n) return;
      const std::size_t k = std::min(std::size_t(m.threads), n - first);
      buffer.assign(k * payload, 0.0);
      m.sent.clear();
      for (std::size_t c = 0; c < k; ++c) {
        pack(first + c, buffer.data() + c * payload);
        m.sent.push_back(first + c);
      }
      send_doubles(team, m.rank, kWork, buffer.data(), buffer.size());
      ++outstanding;
    };
    const auto take_values = [&](int from) {
      const auto it = s.slot.find(from);
      if (it == s.slot.end() || s.members[it->second].sent.empty())
        throw Error(ErrorKind::Internal,
                    "mpi: values from rank " + std::to_string(from) + ", which has no chunk");
      State::Member& m = s.members[it->second];
      if (message.size() != m.sent.size() * width + kAccounting)
        throw Error(ErrorKind::Internal, "mpi: rank " + std::to_string(from) + " sent " +
                                             std::to_string(message.size()) + " numbers for " +
                                             std::to_string(m.sent.size()) + " items");
      for (std::size_t c = 0; c < m.sent.size(); ++c)
        std::copy(message.begin() + std::ptrdiff_t(c * width),
                  message.begin() + std::ptrdiff_t((c + 1) * width),
                  values.begin() + std::ptrdiff_t(m.sent[c] * width));
      done.items += static_cast<long long>(m.sent.size());
      done.work += static_cast<long long>(message[message.size() - 2]);
      done.cpu_s += message.back();
      m.sent.clear();
      m.computed = true;
      --outstanding;
      send_chunk(m);
    };
    try {
      for (State::Member& m : s.members) send_chunk(m);
      while (next < n || outstanding > 0) {
        const Received r =
            team.open ? receive_doubles(team, {{MPI_ANY_SOURCE, kValues}, {MPI_ANY_SOURCE, kHello}},
                                        message, false)
                      : receive_doubles(team, {{MPI_ANY_SOURCE, kValues}}, message, false);
        if (r.which == 0) {
          take_values(r.from);
        } else if (r.which == 1) {
          const std::string wrong = s.admit(r.from, message);
          if (!wrong.empty()) throw Error(ErrorKind::Internal, "mpi: " + wrong);
          send_chunk(s.members.back());
        } else {
          // a member's values come within a rollout; a first hello may take a while
          std::this_thread::sleep_for(std::chrono::microseconds(outstanding ? 50 : 1000));
        }
      }
    } catch (...) {
      fail();  // a member's chunk may still be under way: the error ends the job
    }
  };

  // the leader's own threads, the calling one as thread 0, an item at a time
  std::vector<std::vector<double>> local(std::size_t(s.own_threads), std::vector<double>(payload));
  {
    std::optional<std::thread> dispatcher;
    if (team.open || !s.members.empty()) dispatcher.emplace(dispatch);
    try {
      parallel_for(next, n, s.own_threads, [&](std::size_t i, int thread) {
        double* x = local[std::size_t(thread)].data();
        pack(i, x);
        compute(x, values.data() + i * width, thread);
      });
    } catch (...) {
      fail();  // the dispatcher still ends its members' chunks
    }
    if (dispatcher) dispatcher->join();
  }
  remote_work += done;
  if (failure) std::rethrow_exception(failure);
  return values;
}

void serve_items(const MpiTeam& team, int threads, ItemShape shape, const ItemCompute& compute,
                 const std::function<long long()>& work_done) {
  check_threads(threads);
  const double hello[4] = {double(threads), double(shape.payload), double(shape.values),
                           shape.check};
  send_doubles(team, team.leader, kHello, hello, 4);
  // the world's members are stopped by their leader, an open team's by rank 0
  const int stopper = team.open ? 0 : team.leader;
  std::vector<double> buffer, values, work, cpu;
  while (true) {
    const Received r =
        receive_doubles(team, {{team.leader, kWork}, {stopper, kStop}}, buffer, true);
    if (r.which == 1) return;
    const std::size_t k = shape.payload ? buffer.size() / shape.payload : 0;
    values.assign(k * shape.values + kAccounting, 0.0);
    work.assign(k, 0.0), cpu.assign(k, 0.0);
    parallel_for(k, threads, [&](std::size_t c, int thread) {
      const long long w0 = work_done ? work_done() : 0;
      const double t0 = thread_cpu_seconds();
      compute(buffer.data() + c * shape.payload, values.data() + c * shape.values, thread);
      cpu[c] = thread_cpu_seconds() - t0;
      work[c] = double((work_done ? work_done() : 0) - w0);
    });
    for (std::size_t c = 0; c < k; ++c)
      values[values.size() - 2] += work[c], values.back() += cpu[c];
    send_doubles(team, team.leader, kValues, values.data(), values.size());
  }
}

// ---- a tuning's batches ----------------------------------------------------------------------

struct MpiEvaluator::State {
  const Problem* problem;
  std::vector<std::unique_ptr<Workspace>> scratch;  // one per leader thread
  ItemSpreader spreader;
  State(const MpiTeam& team, int threads, const Problem& p)
      : problem(&p), scratch(workspaces(p, threads)), spreader(team, threads, shape_of(p)) {}
};

MpiEvaluator::MpiEvaluator(const MpiTeam& team, int threads, const Problem& problem)
    : state_(std::make_unique<State>(team, threads, problem)) {}

MpiEvaluator::~MpiEvaluator() = default;

int MpiEvaluator::workers() const {
  return state_->spreader.threads();
}

int MpiEvaluator::ranks() const {
  return state_->spreader.ranks();
}

void MpiEvaluator::evaluate(Problem& problem, const std::vector<Vector>& xs,
                            std::vector<double>& fitness) {
  State& s = *state_;
  if (&problem != s.problem)
    throw Error(ErrorKind::Internal, "mpi: an evaluator evaluates the problem it was made for");
  const std::size_t dim = problem.dimension();
  const int parts = std::max(1, problem.parts());
  const auto pack = [&](std::size_t i, double* out) {
    const Vector& x = xs[i / std::size_t(parts)];
    std::copy(x.begin(), x.end(), out);
    out[dim] = double(i % std::size_t(parts));
  };
  const std::vector<double> values =
      s.spreader.run(xs.size() * std::size_t(parts), pack, item_fitness(problem, s.scratch));
  // aggregated as ThreadPoolEvaluator aggregates
  fitness.assign(xs.size(), 0.0);
  for (std::size_t i = 0; i < xs.size(); ++i)
    fitness[i] = parts == 1
                     ? values[i]
                     : sanitize_fitness(problem.aggregate(values.data() + i * std::size_t(parts)));
  evaluations_ += long(xs.size());
}

void serve_mpi(const MpiTeam& team, const Problem& problem, int threads) {
  check_threads(threads);
  auto scratch = workspaces(problem, threads);
  serve_items(team, threads, shape_of(problem), item_fitness(problem, scratch),
              [&problem] { return problem.work_done_on_this_thread(); });
}

#else  // no MPI in this build

namespace {
[[noreturn]] void no_mpi() {
  throw_bad_setting("mpi",
                    "--mpi: this build of urtrace has no MPI (configure it with OpenMPI installed: "
                    "Debian's libopenmpi-dev and openmpi-bin, which `make deps` installs)");
}
}  // namespace

bool mpi_built() {
  return false;
}
MpiWorld::MpiWorld() {
  no_mpi();
}
MpiWorld::~MpiWorld() = default;
void MpiWorld::abort(int code) const {
  std::_Exit(code);
}
void send_bytes(const MpiWorld&, int, int, const std::string&) {
  no_mpi();
}
ByteMessage receive_bytes(const MpiWorld&, int, const std::vector<int>&) {
  no_mpi();
}
MpiTeam::MpiTeam(const MpiWorld& w) : world(&w) {}
MpiTeam::MpiTeam(const MpiWorld& w, int, int) : world(&w), open(true) {
  no_mpi();
}
int max_team_tag_base(const MpiWorld&) {
  return 0;
}
void release_helper(const MpiTeam&, int) {
  no_mpi();
}
RemoteWork remote_work_on_this_thread() {
  return {};
}
struct ItemSpreader::State {};
ItemSpreader::ItemSpreader(const MpiTeam&, int, ItemShape) {
  no_mpi();
}
ItemSpreader::~ItemSpreader() = default;
int ItemSpreader::threads() const {
  return 0;
}
int ItemSpreader::ranks() const {
  return 0;
}
std::vector<double> ItemSpreader::run(std::size_t, const std::function<void(std::size_t, double*)>&,
                                      const ItemCompute&) {
  no_mpi();
}
void serve_items(const MpiTeam&, int, ItemShape, const ItemCompute&,
                 const std::function<long long()>&) {
  no_mpi();
}
struct MpiEvaluator::State {};
MpiEvaluator::MpiEvaluator(const MpiTeam&, int, const Problem&) {
  no_mpi();
}
MpiEvaluator::~MpiEvaluator() = default;
int MpiEvaluator::workers() const {
  return 0;
}
int MpiEvaluator::ranks() const {
  return 0;
}
void MpiEvaluator::evaluate(Problem&, const std::vector<Vector>&, std::vector<double>&) {
  no_mpi();
}
void serve_mpi(const MpiTeam&, const Problem&, int) {
  no_mpi();
}

#endif

}  // namespace urtrace::tune
