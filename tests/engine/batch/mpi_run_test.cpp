// How the ranks of an MPI job agree before a run, without mpirun: a group of
// threads in this process stands in for the ranks and performs the same
// collectives (every member must call the same ones in the same order, as
// with MPI; a rank that skips one fails the test instead of hanging it).
#include "safeprio/engine/batch/mpi_run.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace safeprio::engine {
namespace {

// The shared side of an in-process rank group.
class ThreadRanks {
 public:
  explicit ThreadRanks(int size) : size_(size), calls_(static_cast<std::size_t>(size), 0) {}

  class Member final : public RankGroup {
   public:
    Member(ThreadRanks& group, int rank) : group_(group), rank_(rank) {}
    int rank() const override { return rank_; }
    int size() const override { return group_.size_; }
    int first_failure(bool ok) const override {
      const auto all = group_.exchange(rank_, "first_failure", ok ? 1 : 0);
      for (std::size_t r = 0; r < all.size(); ++r)
        if (all[r] == 0) return static_cast<int>(r);
      return -1;
    }
    std::uint64_t broadcast(std::uint64_t value) const override {
      return group_.exchange(rank_, "broadcast", value).front();
    }
    std::vector<int> all_gather(int value) const override {
      const auto all = group_.exchange(rank_, "all_gather", static_cast<std::uint64_t>(value));
      return std::vector<int>(all.begin(), all.end());
    }

   private:
    ThreadRanks& group_;
    int rank_;
  };

 private:
  struct Round {
    std::vector<std::uint64_t> values;
    std::vector<std::string> operations;
    int arrived = 0;
  };

  // Every rank's value of its next collective, once all ranks called one.
  std::vector<std::uint64_t> exchange(int rank, const std::string& operation, std::uint64_t value) {
    std::unique_lock lock(mutex_);
    Round& round = rounds_[calls_[static_cast<std::size_t>(rank)]++];
    round.values.resize(static_cast<std::size_t>(size_));
    round.operations.resize(static_cast<std::size_t>(size_));
    round.values[static_cast<std::size_t>(rank)] = value;
    round.operations[static_cast<std::size_t>(rank)] = operation;
    ++round.arrived;
    changed_.notify_all();
    if (!changed_.wait_for(lock, std::chrono::seconds(20), [&] { return round.arrived == size_; }))
      throw std::runtime_error("rank " + std::to_string(rank) + " waits in " + operation +
                               ", which another rank never calls");
    for (const auto& other : round.operations)
      if (other != operation) throw std::runtime_error("ranks call " + operation + " and " + other + " together");
    return round.values;
  }

  const int size_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<long> calls_;
  std::map<long, Round> rounds_;
};

struct RankInput {
  std::string load_error;
  std::uint64_t fingerprint = 0;
  int threads = 1;
};

// Runs agree_on_experiment on one thread per rank.
std::vector<RankAgreement> agree(const std::vector<RankInput>& inputs) {
  ThreadRanks group(static_cast<int>(inputs.size()));
  std::vector<RankAgreement> out(inputs.size());
  std::vector<std::string> errors(inputs.size());
  std::vector<std::thread> ranks;
  for (std::size_t r = 0; r < inputs.size(); ++r)
    ranks.emplace_back([&, r] {
      try {
        const ThreadRanks::Member member(group, static_cast<int>(r));
        out[r] = agree_on_experiment(member, inputs[r].load_error, inputs[r].fingerprint, inputs[r].threads);
      } catch (const std::exception& e) {
        errors[r] = e.what();
      }
    });
  for (auto& t : ranks) t.join();
  for (std::size_t r = 0; r < inputs.size(); ++r) EXPECT_EQ(errors[r], "") << "rank " << r;
  return out;
}

TEST(MpiRun, RanksThatLoadedTheSameExperimentShareTheirSlots) {
  const auto out = agree({{"", 77, 2}, {"", 77, 1}, {"", 77, 3}});
  for (const auto& a : out) {
    EXPECT_TRUE(a.agreed());
    EXPECT_EQ(a.error, "");
    EXPECT_EQ(a.slots, (std::vector<int>{2, 1, 3}));
  }
}

TEST(MpiRun, TheLowestRankThatFailedToLoadSaysWhyAndEveryRankStops) {
  const auto out = agree({{"", 77, 1}, {"a.yaml: seed: expected an integer", 0, 1}, {"a.yaml: missing", 0, 1}});
  for (std::size_t r = 0; r < out.size(); ++r) {
    EXPECT_FALSE(out[r].agreed()) << r;
    EXPECT_EQ(out[r].failed_rank, 1) << r;
    EXPECT_TRUE(out[r].slots.empty()) << r;
  }
  EXPECT_EQ(out[1].error, "a.yaml: seed: expected an integer");
  EXPECT_EQ(out[0].error, "");
  EXPECT_EQ(out[2].error, "");  // rank 2 failed too, but rank 1 speaks
}

TEST(MpiRun, ARankWithAnotherExperimentThanRankZeroIsNamed) {
  const auto out = agree({{"", 77, 1}, {"", 77, 1}, {"", 78, 1}, {"", 79, 1}});
  for (std::size_t r = 0; r < out.size(); ++r) {
    EXPECT_EQ(out[r].failed_rank, 2) << r;
    EXPECT_TRUE(out[r].slots.empty()) << r;
  }
  EXPECT_NE(out[2].error.find("rank 2 has another scenario or safeprio version than rank 0"), std::string::npos)
      << out[2].error;
  for (std::size_t r : {0u, 1u, 3u}) EXPECT_EQ(out[r].error, "") << r;
}

TEST(MpiRun, RankZeroDefinesTheExperiment) {
  // Ranks 1 and 2 agree with each other, not with rank 0: rank 1 is the one named.
  const auto out = agree({{"", 5, 1}, {"", 6, 1}, {"", 6, 1}});
  for (const auto& a : out) EXPECT_EQ(a.failed_rank, 1);
  EXPECT_NE(out[1].error.find("rank 1 has another scenario"), std::string::npos) << out[1].error;
}

TEST(MpiRun, ASingleRankAgreesWithItself) {
  const auto out = agree({{"", 1, 4}});
  ASSERT_TRUE(out[0].agreed());
  EXPECT_EQ(out[0].slots, std::vector<int>{4});
}

}  // namespace
}  // namespace safeprio::engine
