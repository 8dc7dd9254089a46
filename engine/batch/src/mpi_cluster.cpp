#include "safeprio/engine/batch/mpi_cluster.hpp"
#include "safeprio/optimize/fork_join.hpp"

#include <cstdlib>
#include <stdexcept>

#ifdef SAFEPRIO_HAVE_MPI
// Only the C API: the deprecated C++ bindings warn and are not needed.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>

#include <oneapi/tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <type_traits>
#include <limits>
#include <mutex>
#endif

namespace safeprio::engine {

#ifndef SAFEPRIO_HAVE_MPI

bool mpi_built() { return false; }

MpiSession::MpiSession() {
  throw std::invalid_argument(
      "--mpi: this safeprio was built without MPI (configure with SAFEPRIO_WITH_MPI=ON and an MPI library installed)");
}
MpiSession::~MpiSession() = default;
int MpiSession::first_failure(bool) const { return -1; }
std::uint64_t MpiSession::broadcast(std::uint64_t value) const { return value; }
std::vector<int> MpiSession::all_gather(int value) const { return {value}; }
void MpiSession::abort(int code) const { std::exit(code); }

struct MpiDispatcher::Channel {};
MpiDispatcher::MpiDispatcher(const MpiSession&, std::vector<int>, int) {
  throw std::invalid_argument("MpiDispatcher: this safeprio was built without MPI");
}
MpiDispatcher::~MpiDispatcher() = default;
void MpiDispatcher::finish(int) {}
MpiTraffic MpiDispatcher::traffic() const { return {}; }

int serve_batches(const MpiSession&, const RolloutProblem&, int) {
  throw std::invalid_argument("serve_batches: this safeprio was built without MPI");
}

#else

namespace {

enum Tag : int { kWork = 1, kResult = 2, kStop = 3 };

void check(int code, const char* call) {
  if (code == MPI_SUCCESS) return;
  char text[MPI_MAX_ERROR_STRING];
  int length = 0;
  MPI_Error_string(code, text, &length);
  throw std::runtime_error(std::string(call) + ": " + std::string(text, static_cast<std::size_t>(length)));
}

// Messages are flat byte buffers: fixed-size fields copied as their bytes,
// so a double arrives bit for bit (NaN payloads included). Both ends run the
// same build, hence the same byte order and sizes.
class Writer {
 public:
  explicit Writer(std::vector<char>& buffer) : buffer_(buffer) { buffer_.clear(); }
  template <typename T>
  void put(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes(&value, sizeof value);
  }
  void bytes(const void* data, std::size_t size) {
    const char* p = static_cast<const char*>(data);
    buffer_.insert(buffer_.end(), p, p + size);
  }

 private:
  std::vector<char>& buffer_;
};

class Reader {
 public:
  Reader(const std::vector<char>& buffer, int source) : buffer_(buffer), source_(source) {}
  template <typename T>
  T get() {
    T value;
    bytes(&value, sizeof value);
    return value;
  }
  void bytes(void* data, std::size_t size) {
    if (size > buffer_.size() - offset_)
      throw std::runtime_error("MPI message from rank " + std::to_string(source_) + ": truncated (" +
                               std::to_string(buffer_.size()) + " bytes)");
    std::memcpy(data, buffer_.data() + offset_, size);
    offset_ += size;
  }
  bool done() const { return offset_ == buffer_.size(); }

 private:
  const std::vector<char>& buffer_;
  int source_;
  std::size_t offset_ = 0;
};

// Polling for a message: a few quick probes, then sleeps growing to 200 µs,
// so that an idle rank does not keep a core busy (a blocking MPI receive
// spins in most implementations) while a rollout of milliseconds still hears
// its result within a small fraction of its time.
class Backoff {
 public:
  void reset() { rounds_ = 0; }
  void pause() {
    if (++rounds_ <= 64) {
      std::this_thread::yield();
      return;
    }
    const int shift = std::min(rounds_ - 64, 8);
    std::this_thread::sleep_for(std::chrono::microseconds(std::min(200, 1 << shift)));
  }

 private:
  int rounds_ = 0;
};

// Receives the message that `status` announced into `buffer`.
void receive(std::vector<char>& buffer, const MPI_Status& status) {
  int size = 0;
  check(MPI_Get_count(&status, MPI_BYTE, &size), "MPI_Get_count");
  buffer.resize(static_cast<std::size_t>(size));
  check(MPI_Recv(buffer.data(), size, MPI_BYTE, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE),
        "MPI_Recv");
}

void send(const std::vector<char>& buffer, int rank, int tag) {
  if (buffer.size() > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw std::runtime_error("MPI message too large");
  check(MPI_Send(buffer.data(), static_cast<int>(buffer.size()), MPI_BYTE, rank, tag, MPI_COMM_WORLD), "MPI_Send");
}

// Evaluation flags in a result message.
constexpr std::uint8_t kObjectiveEvaluated = 1, kFailed = 2;

void put_evaluation(Writer& w, const optimize::Evaluation& e, bool failed) {
  w.put<std::uint8_t>(static_cast<std::uint8_t>((e.objective_evaluated ? kObjectiveEvaluated : 0) | (failed ? kFailed : 0)));
  w.put(e.f);
  w.put(static_cast<std::uint32_t>(e.g.size()));
  w.bytes(e.g.data(), e.g.size() * sizeof(double));
  w.put(static_cast<std::uint32_t>(e.status.size()));
  w.bytes(e.status.data(), e.status.size());
  w.put(static_cast<std::int32_t>(e.rollouts));
  w.put(static_cast<std::int32_t>(e.unsafe_rollouts));
}

// One rollout's outcome, what the aggregation needs (robust_aggregation.hpp).
constexpr std::uint8_t kFitnessComputed = 4, kDiverged = 8;

void put_rollout(Writer& w, const RolloutResult& r, bool failed) {
  w.put<std::uint8_t>(static_cast<std::uint8_t>((r.fitness_computed ? kFitnessComputed : 0) |
                                                (r.diverged ? kDiverged : 0) | (failed ? kFailed : 0)));
  w.put(r.fitness);
  w.put(static_cast<std::int32_t>(r.steps));
  w.put(static_cast<std::uint32_t>(r.constraints.size()));
  w.bytes(r.constraints.data(), r.constraints.size() * sizeof(double));
  w.put(static_cast<std::uint32_t>(r.status.size()));
  w.bytes(r.status.data(), r.status.size());
}

bool get_rollout(Reader& in, RolloutResult& r) {
  const auto flags = in.get<std::uint8_t>();
  r.fitness_computed = (flags & kFitnessComputed) != 0;
  r.diverged = (flags & kDiverged) != 0;
  r.fitness = in.get<double>();
  r.steps = in.get<std::int32_t>();
  r.constraints.resize(in.get<std::uint32_t>());
  in.bytes(r.constraints.data(), r.constraints.size() * sizeof(double));
  r.status.resize(in.get<std::uint32_t>());
  in.bytes(r.status.data(), r.status.size());
  return (flags & kFailed) == 0;
}

// Returns false when the sender marked the evaluation failed (its status is the message).
bool get_evaluation(Reader& r, optimize::Evaluation& e) {
  const auto flags = r.get<std::uint8_t>();
  e.objective_evaluated = (flags & kObjectiveEvaluated) != 0;
  e.f = r.get<double>();
  e.g.resize(r.get<std::uint32_t>());
  r.bytes(e.g.data(), e.g.size() * sizeof(double));
  e.status.resize(r.get<std::uint32_t>());
  r.bytes(e.status.data(), e.status.size());
  e.rollouts = r.get<std::int32_t>();
  e.unsafe_rollouts = r.get<std::int32_t>();
  return (flags & kFailed) == 0;
}

}  // namespace

bool mpi_built() { return true; }

MpiSession::MpiSession() {
  int provided = MPI_THREAD_SINGLE;
  check(MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SERIALIZED, &provided), "MPI_Init_thread");
  if (provided < MPI_THREAD_SERIALIZED) {
    MPI_Finalize();
    throw std::runtime_error("--mpi: the MPI library gives thread level " + std::to_string(provided) +
                             ", safeprio needs MPI_THREAD_SERIALIZED (" + std::to_string(MPI_THREAD_SERIALIZED) + ")");
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiSession::~MpiSession() { MPI_Finalize(); }

int MpiSession::first_failure(bool ok) const {
  int mine = ok ? size_ : rank_, lowest = size_;
  check(MPI_Allreduce(&mine, &lowest, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD), "MPI_Allreduce");
  return lowest == size_ ? -1 : lowest;
}

std::uint64_t MpiSession::broadcast(std::uint64_t value) const {
  check(MPI_Bcast(&value, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD), "MPI_Bcast");
  return value;
}

void MpiSession::abort(int code) const {
  MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);  // MPI_Abort should not return
}

std::vector<int> MpiSession::all_gather(int value) const {
  std::vector<int> all(static_cast<std::size_t>(size_));
  check(MPI_Allgather(&value, 1, MPI_INT, all.data(), 1, MPI_INT, MPI_COMM_WORLD), "MPI_Allgather");
  return all;
}

struct MpiDispatcher::Channel {
  struct Worker {
    int rank = 0;
    std::size_t slots = 1;
    std::vector<CandidateQueue::Item*> items;  ///< in flight, in message order
    long rollouts = 0;                          ///< single rollouts sent to it so far
  };
  std::vector<Worker> workers;
  int dimension = 0;
  std::atomic<int> exit_code{2};
  mutable std::mutex traffic_mutex;
  MpiTraffic traffic;

  void run(CandidateQueue& queue);
  void send_work(Worker& w, std::vector<char>& buffer);
  void take_result(CandidateQueue& queue, const MPI_Status& status, std::vector<char>& buffer);
};

void MpiDispatcher::Channel::send_work(Worker& w, std::vector<char>& buffer) {
  Writer out(buffer);
  out.put(static_cast<std::uint32_t>(w.items.size()));
  out.put(static_cast<std::uint32_t>(dimension));
  for (const auto* item : w.items) {
    if (item->x->size() != dimension)
      throw std::invalid_argument("MpiDispatcher: a candidate of size " + std::to_string(item->x->size()) +
                                  ", expected " + std::to_string(dimension));
    out.put(static_cast<std::uint8_t>(item->mode));
    out.put(static_cast<std::int32_t>(item->rollout));
    out.bytes(item->x->data(), static_cast<std::size_t>(dimension) * sizeof(double));
  }
  send(buffer, w.rank, kWork);
  std::lock_guard lock(traffic_mutex);
  ++traffic.messages;
  for (const auto* item : w.items) {
    if (item->rollout < 0) {
      ++traffic.candidates;
    } else {
      ++traffic.rollouts;
      ++traffic.rollouts_by_rank[static_cast<std::size_t>(w.rank)];
    }
  }
}

void MpiDispatcher::Channel::take_result(CandidateQueue& queue, const MPI_Status& status, std::vector<char>& buffer) {
  receive(buffer, status);
  Worker* w = nullptr;
  for (auto& candidate : workers)
    if (candidate.rank == status.MPI_SOURCE) w = &candidate;
  if (!w || w->items.empty())
    throw std::runtime_error("MPI: a result from rank " + std::to_string(status.MPI_SOURCE) + " that sent no work");
  Reader in(buffer, status.MPI_SOURCE);
  const auto steps = in.get<std::int64_t>();
  const auto count = in.get<std::uint32_t>();
  if (count != w->items.size())
    throw std::runtime_error("MPI: rank " + std::to_string(w->rank) + " returned " + std::to_string(count) +
                             " evaluations for " + std::to_string(w->items.size()) + " candidates");
  for (auto* item : w->items) {
    const bool ok = item->rollout < 0 ? get_evaluation(in, *item->out) : get_rollout(in, *item->result);
    if (!ok)
      item->error = std::make_exception_ptr(std::runtime_error(
          "rank " + std::to_string(w->rank) + ": " + (item->rollout < 0 ? item->out->status : item->result->status)));
    item->remote_steps = 0;
  }
  if (!in.done()) throw std::runtime_error("MPI: rank " + std::to_string(w->rank) + ": trailing bytes in a result");
  w->items.front()->remote_steps = steps;
  queue.finish(w->items);
  w->items.clear();
}

void MpiDispatcher::Channel::run(CandidateQueue& queue) {
  std::vector<char> buffer;
  Backoff backoff;
  for (;;) {
    bool progressed = false, busy = false;
    for (auto& w : workers) {
      if (w.items.empty() && queue.take(w.items, w.slots) > 0) {
        send_work(w, buffer);
        progressed = true;
      }
      busy = busy || !w.items.empty();
    }
    int flag = 0;
    MPI_Status status;
    check(MPI_Iprobe(MPI_ANY_SOURCE, kResult, MPI_COMM_WORLD, &flag, &status), "MPI_Iprobe");
    if (flag) {
      take_result(queue, status, buffer);
      backoff.reset();
      continue;
    }
    if (progressed) {
      backoff.reset();
    } else if (busy) {
      backoff.pause();
    } else if (queue.closed()) {
      break;
    } else {
      queue.wait_for_work();
    }
  }
  const int code = exit_code.load();
  for (const auto& w : workers)
    check(MPI_Send(&code, 1, MPI_INT, w.rank, kStop, MPI_COMM_WORLD), "MPI_Send");
}

MpiDispatcher::MpiDispatcher(const MpiSession& session, std::vector<int> slots, int dimension)
    : queue_(std::make_unique<CandidateQueue>()), channel_(std::make_unique<Channel>()) {
  if (session.rank() != 0) throw std::logic_error("MpiDispatcher: rank 0 only");
  if (static_cast<int>(slots.size()) != session.size())
    throw std::invalid_argument("MpiDispatcher: one slot count per rank expected");
  channel_->dimension = dimension;
  channel_->traffic.rollouts_by_rank.assign(static_cast<std::size_t>(session.size()), 0);
  for (int r = 1; r < session.size(); ++r) {
    const int n = std::max(1, slots[static_cast<std::size_t>(r)]);
    channel_->workers.push_back({r, static_cast<std::size_t>(n), {}});
    concurrency_ += n;
  }
  thread_ = std::thread([this] {
    try {
      channel_->run(*queue_);
    } catch (const std::exception& e) {
      // The communication state is unknown now; nothing can be finished.
      std::fprintf(stderr, "safeprio: error: rank 0 communication thread: %s\n", e.what());
      MPI_Abort(MPI_COMM_WORLD, 1);
    }
  });
}

MpiDispatcher::~MpiDispatcher() { finish(2); }

void MpiDispatcher::finish(int exit_code) {
  if (finished_) return;
  finished_ = true;
  channel_->exit_code.store(exit_code);
  queue_->close();
  thread_.join();
}

MpiTraffic MpiDispatcher::traffic() const {
  std::lock_guard lock(channel_->traffic_mutex);
  return channel_->traffic;
}

int serve_batches(const MpiSession& session, const RolloutProblem& problem, int threads) {
  const BatchEvaluator local(problem, threads);
  std::vector<char> buffer, reply;
  std::vector<Eigen::VectorXd> candidates;
  std::vector<optimize::EvaluationMode> modes;
  std::vector<int> rollout_of;
  std::vector<optimize::Evaluation> results;
  std::vector<RolloutResult> rollouts;
  std::vector<std::string> errors;
  const int dimension = problem.dimension();
  Backoff backoff;
  for (;;) {
    int flag = 0;
    MPI_Status status;
    check(MPI_Iprobe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status), "MPI_Iprobe");
    if (!flag) {
      backoff.pause();
      continue;
    }
    backoff.reset();
    if (status.MPI_TAG == kStop) {
      int code = 0;
      check(MPI_Recv(&code, 1, MPI_INT, 0, kStop, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
      return code;
    }
    receive(buffer, status);
    Reader in(buffer, 0);
    const auto count = in.get<std::uint32_t>();
    if (in.get<std::uint32_t>() != static_cast<std::uint32_t>(dimension))
      throw std::runtime_error("rank " + std::to_string(session.rank()) +
                               ": rank 0 sent candidates of another dimension (different scenarios?)");
    candidates.resize(count);
    modes.resize(count);
    rollout_of.resize(count);
    for (std::uint32_t i = 0; i < count; ++i) {
      modes[i] = static_cast<optimize::EvaluationMode>(in.get<std::uint8_t>());
      rollout_of[i] = in.get<std::int32_t>();
      if (rollout_of[i] < -1 || rollout_of[i] >= problem.rollouts())
        throw std::runtime_error("rank " + std::to_string(session.rank()) + ": rank 0 sent rollout " +
                                 std::to_string(rollout_of[i]) + " of " + std::to_string(problem.rollouts()) +
                                 " (different scenarios?)");
      candidates[i].resize(dimension);
      in.bytes(candidates[i].data(), static_cast<std::size_t>(dimension) * sizeof(double));
    }
    results.assign(count, {});
    rollouts.assign(count, {});
    errors.assign(count, {});
    const long steps_before = problem.simulated_steps();
    optimize::ForkJoin edges;
    local.execute(edges.task([&] {
      tbb::parallel_for(std::uint32_t{0}, count, edges.task([&](std::uint32_t i) {
        try {
          // A single rollout adds no steps to the problem's count: rank 0
          // counts them when it aggregates the candidate's rollouts.
          if (rollout_of[i] < 0)
            results[i] = problem.evaluate(candidates[i], modes[i]);
          else
            rollouts[i] = problem.rollout(rollout_of[i], candidates[i], problem.rollout_options(modes[i]));
        } catch (const std::exception& e) {
          errors[i] = std::string("evaluation failed: ") + e.what();
        }
      }));
    }));
    edges.join();
    Writer out(reply);
    out.put(static_cast<std::int64_t>(problem.simulated_steps() - steps_before));
    out.put(count);
    for (std::uint32_t i = 0; i < count; ++i) {
      const bool failed = !errors[i].empty();
      if (rollout_of[i] >= 0) {
        if (failed) rollouts[i].status = errors[i];
        put_rollout(out, rollouts[i], failed);
        continue;
      }
      if (failed) results[i].status = errors[i];
      put_evaluation(out, results[i], failed);
    }
    send(reply, 0, kResult);
  }
}

#endif

}  // namespace safeprio::engine
