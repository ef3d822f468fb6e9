#pragma once
// Tunings across processes with MPI (mpirun, srun): a team's leader (rank 0 of `tune --mpi`; the
// rank that runs a study part under `paper --mpi`) runs the algorithm, its checkpoints and all
// output; every batch's evaluations — each (candidate, part) of a robust fitness — are handed to
// the team's members as they become free (a rollout that diverges ends early, so a static split
// would leave ranks idle), each evaluating with its own threads. Every value lands at its item's
// index and the leader aggregates them as ThreadPoolEvaluator does, so a seed gives one result
// for any number of ranks and threads, and whichever ranks helped. In a build without MPI every
// entry point throws Error(BadInput) "mpi" saying so.

#include <cstddef>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "urtrace/tune/problem.hpp"

namespace urtrace::tune {

/// Whether this build of urtrace has MPI (OpenMPI found at configure time).
bool mpi_built();

/// This process's MPI world: MPI_Init_thread (serialized: one thread at a time calls MPI, the
/// byte messages below under the world's lock) when made, MPI_Finalize when destroyed. One per
/// process.
class MpiWorld {
 public:
  MpiWorld();
  ~MpiWorld();
  MpiWorld(const MpiWorld&) = delete;
  MpiWorld& operator=(const MpiWorld&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }
  int tag_bound() const { return tag_bound_; }  ///< the largest tag (MPI_TAG_UB)
  /// Ends every rank of the job (MPI_Abort) with exit code `code`.
  [[noreturn]] void abort(int code) const;
  std::mutex& lock() const { return lock_; }

 private:
  int rank_ = 0, size_ = 1, tag_bound_ = 32767;
  mutable std::mutex lock_;
};

/// A message of bytes (a whole result: a study part's files) to rank `to` under `tag` (16 … 99:
/// 1 … 4 are the world team's, kMinTeamTagBase and up the open teams'). Any thread may call it: it
/// takes the world's lock.
void send_bytes(const MpiWorld& world, int to, int tag, const std::string& bytes);

/// The next message from rank `from` (-1: any) under one of `tags`: waits without holding the
/// world's lock (a look every millisecond), so other threads' messages go on. Returns the sender,
/// the tag and the bytes.
struct ByteMessage {
  int from = -1, tag = 0;
  std::string bytes;
};
ByteMessage receive_bytes(const MpiWorld& world, int from, const std::vector<int>& tags);

/// Computes one item's values from its payload (`payload` doubles in, `values` out) on worker
/// thread `thread` of its rank (0 … threads − 1, for per-thread scratch).
using ItemCompute = std::function<void(const double* payload, double* values, int thread)>;

/// What every item of a spreader is, the same on every rank: doubles of payload and of values
/// per item, and `check`, a number the ranks must agree on (a problem's parts, an ensemble's
/// size) or rank 0 refuses to start.
struct ItemShape {
  std::size_t payload = 0, values = 1;
  double check = 0;
};

/// Who computes one spreader's items, and under which tags.
///
/// - The whole world (what `tune --mpi` and `track --ensemble --mpi` use, and what a world
///   converts to): leader 0, every other rank a member from the start, tags 1 … 4, each member
///   told to stop when the leader's spreader ends.
/// - A study part's team (`paper --mpi`, open): its leader is the rank that runs the part, it
///   starts alone, ranks the study lends it join between chunks (their hello under its tags), and
///   rank 0 releases each of them (release_helper) once the part has ended. Its tags, `tag_base` +
///   1 … 4, are the part's own, so that the teams of parts running at once never take each other's
///   messages; several threads of rank 0 may lead teams at once, every call under the world's lock.
struct MpiTeam {
  MpiTeam(const MpiWorld& world);  // NOLINT(google-explicit-constructor): the world's team
  MpiTeam(const MpiWorld& world, int leader, int tag_base);  ///< an open team
  const MpiWorld* world;
  int leader = 0;
  int tag_base = 0;
  bool open = false;
  bool leading() const { return world->rank() == leader; }
};

/// The tags of open teams start here.
inline constexpr int kMinTeamTagBase = 100;
/// The largest tag base an open team may have here (the MPI's tag bound less the team's tags).
int max_team_tag_base(const MpiWorld& world);

/// Rank 0 of a study: ends helper `rank`'s service of `team` (after the team's part has ended,
/// so that no chunk of it is under way).
void release_helper(const MpiTeam& team, int rank);

/// The items other ranks computed for this thread's spreaders since the process started, their
/// work (the problem's units: Problem::work_done_on_this_thread) and CPU seconds: a study part
/// adds what its helpers did to its own figures.
struct RemoteWork {
  long long items = 0;
  long long work = 0;
  double cpu_s = 0;
  RemoteWork& operator+=(const RemoteWork& o) {
    items += o.items, work += o.work, cpu_s += o.cpu_s;
    return *this;
  }
  /// What was done since `start` (an earlier reading).
  RemoteWork operator-(const RemoteWork& start) const {
    return {items - start.items, work - start.work, cpu_s - start.cpu_s};
  }
};
RemoteWork remote_work_on_this_thread();

/// The leader's side of spreading items: the team's members run serve_items() with the same
/// shape (the world's: made when they all have said hello; destroying it lets them return). run()
/// computes items on the leader's threads, one at a time as each claims the next, while a
/// dispatching thread hands each member a chunk of as many items as it has threads whenever it
/// is free (and takes an open team's new members); it returns every item's values in item order.
class ItemSpreader {
 public:
  ItemSpreader(const MpiTeam& team, int threads, ItemShape shape);
  ~ItemSpreader();
  ItemSpreader(const ItemSpreader&) = delete;
  ItemSpreader& operator=(const ItemSpreader&) = delete;
  int threads() const;  ///< over every member so far, the leader's own included
  int ranks() const;    ///< the leader and the members that computed some chunk so far
  /// Items 0 … n − 1: `pack(i, payload)` writes item i's payload; `compute` computes the leader's
  /// share. n × shape.values doubles, item by item.
  std::vector<double> run(std::size_t n, const std::function<void(std::size_t, double*)>& pack,
                          const ItemCompute& compute);

  struct State;

 private:
  std::unique_ptr<State> state_;
};

/// A member's side: says hello to the team's leader (its threads and `shape`), then computes
/// with `threads` threads every chunk the leader's ItemSpreader hands it, until it is told to
/// stop (the world's team: by the leader's spreader; an open team: by rank 0). `work_done`, if
/// given, counts the calling thread's work: each chunk's goes back with its values.
void serve_items(const MpiTeam& team, int threads, ItemShape shape, const ItemCompute& compute,
                 const std::function<long long()>& work_done = {});

/// The leader's evaluator of `problem` over its team (the members run serve_mpi() on the same
/// problem: its dimension and parts are checked), `threads` of its own: an ItemSpreader of the
/// batch's (candidate, part) items, aggregated as ThreadPoolEvaluator aggregates them.
class MpiEvaluator final : public BatchEvaluator {
 public:
  MpiEvaluator(const MpiTeam& team, int threads, const Problem& problem);
  ~MpiEvaluator() override;
  MpiEvaluator(const MpiEvaluator&) = delete;
  MpiEvaluator& operator=(const MpiEvaluator&) = delete;
  int workers() const override;  ///< threads over every member so far
  int ranks() const;             ///< ranks that computed so far, the leader included
  /// `problem` must be the one it was made for.
  void evaluate(Problem& problem, const std::vector<Vector>& xs,
                std::vector<double>& fitness) override;

  struct State;

 private:
  std::unique_ptr<State> state_;
};

/// A member: evaluates the items its leader sends of `problem` (which must be the problem the
/// leader tunes: its dimension and parts are checked) with `threads` threads, until told to stop.
void serve_mpi(const MpiTeam& team, const Problem& problem, int threads);

}  // namespace urtrace::tune
