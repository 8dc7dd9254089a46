// checkpoint.json: exact round trip, validation messages, fingerprint checks.
#include "safeprio/engine/experiment/checkpoint.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

namespace safeprio::engine {
namespace {

namespace fs = std::filesystem;

Checkpoint sample() {
  Checkpoint c;
  c.fingerprint = {"0123456789abcdef", "cmaes", 18446744073709551615ull, 400, 2, "0.1.0"};
  c.log_bytes = 1234;
  c.log_rows = 7;
  c.simulated_steps = 123456789;
  c.wall_s = 0.1 + 0.2;  // not representable in a short decimal
  c.resumes = 3;
  c.repetitions.resize(2);
  c.repetitions[0].optimizer_state = {{"sigma", 0.3}, {"x", {1.0 / 3.0, -2.5e-300}}};
  c.repetitions[0].tracker = {-0.123456789012345678, -std::numeric_limits<double>::infinity(), 12, 5, 12};
  c.repetitions[0].log_rows = "0,11,12,5,nan\n";
  c.repetitions[0].wall_s = 4.5;
  return c;
}

void expect_same(const Checkpoint& a, const Checkpoint& b) {
  EXPECT_EQ(a.fingerprint, b.fingerprint);
  EXPECT_EQ(a.log_bytes, b.log_bytes);
  EXPECT_EQ(a.log_rows, b.log_rows);
  EXPECT_EQ(a.simulated_steps, b.simulated_steps);
  EXPECT_EQ(a.wall_s, b.wall_s);
  EXPECT_EQ(a.resumes, b.resumes);
  ASSERT_EQ(a.repetitions.size(), b.repetitions.size());
  for (std::size_t i = 0; i < a.repetitions.size(); ++i) {
    const auto &x = a.repetitions[i], &y = b.repetitions[i];
    EXPECT_EQ(x.optimizer_state, y.optimizer_state);
    EXPECT_EQ(x.tracker.best_fitness, y.tracker.best_fitness);
    EXPECT_EQ(x.tracker.best_feasible, y.tracker.best_feasible);
    EXPECT_EQ(x.tracker.evaluations, y.tracker.evaluations);
    EXPECT_EQ(x.tracker.objective_evaluations, y.tracker.objective_evaluations);
    EXPECT_EQ(x.tracker.iteration, y.tracker.iteration);
    EXPECT_EQ(x.log_rows, y.log_rows);
    EXPECT_EQ(x.wall_s, y.wall_s);
  }
}

TEST(Checkpoint, Fnv1a64MatchesThePublishedTestVectors) {
  EXPECT_EQ(fnv1a64_hex(""), "cbf29ce484222325");
  EXPECT_EQ(fnv1a64_hex("a"), "af63dc4c8601ec8c");
  EXPECT_EQ(fnv1a64_hex("foobar"), "85944171f73967e8");
}

TEST(Checkpoint, FileRoundTripIsExactIncludingInfinitiesAndTheLargestSeed) {
  const fs::path dir = fs::path(SAFEPRIO_BINARY_DIR) / "test-output" / "checkpoint";
  fs::create_directories(dir);
  const std::string file = (dir / "checkpoint.json").string();
  const Checkpoint c = sample();
  write_checkpoint(file, c);
  EXPECT_FALSE(fs::exists(file + ".tmp"));
  expect_same(c, read_checkpoint(file));
  EXPECT_FALSE(read_checkpoint(file).repetitions[1].started());
}

void expect_rejected(const nlohmann::json& j, const std::string& needle) {
  try {
    checkpoint_from_json(j, "dir/checkpoint.json");
    ADD_FAILURE() << "accepted: " << needle;
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("dir/checkpoint.json: " + needle), std::string::npos) << e.what();
  }
}

TEST(Checkpoint, MalformedFieldsAreNamedWithWhatWasExpected) {
  const nlohmann::json good = to_json(sample());
  auto edit = [&](auto change) {
    nlohmann::json j = good;
    change(j);
    return j;
  };
  expect_rejected(edit([](auto& j) { j["format"] = "other"; }), "format: expected \"safeprio-checkpoint\"");
  expect_rejected(edit([](auto& j) { j["format_version"] = 9; }), "format_version: expected 1, got 9");
  expect_rejected(edit([](auto& j) { j.erase("log_bytes"); }), "log_bytes: missing required key");
  expect_rejected(edit([](auto& j) { j["log_rows"] = -1; }), "log_rows: expected a non-negative integer, got -1");
  expect_rejected(edit([](auto& j) { j["fingerprint"]["seed"] = "one"; }), "fingerprint.seed: expected a non-negative");
  expect_rejected(edit([](auto& j) { j["repetitions"].erase(1); }), "repetitions: expected an array of 2 entries");
  expect_rejected(edit([](auto& j) { j["repetitions"][1]["rep"] = 0; }), "repetitions[1].rep: expected 1");
  expect_rejected(edit([](auto& j) { j["repetitions"][0]["tracker"]["best_fitness"] = "big"; }),
                  "repetitions[0].tracker.best_fitness: expected a number or \"nan\"/\"inf\"/\"-inf\", got \"big\"");
  expect_rejected(edit([](auto& j) { j["repetitions"][0]["optimizer_state"] = 3; }),
                  "repetitions[0].optimizer_state: expected an object or null");
  expect_rejected(edit([](auto& j) { j["repetitions"][0]["log_rows"] = 1; }),
                  "repetitions[0].log_rows: expected a string, got 1");
}

TEST(Checkpoint, AnotherExperimentIsRefusedWithEveryDifference) {
  const RunFingerprint was = sample().fingerprint;
  EXPECT_NO_THROW(require_same_experiment(was, was, "c.json"));
  RunFingerprint now = was;
  now.budget = 500;
  now.version = "0.2.0";
  try {
    require_same_experiment(was, now, "c.json");
    FAIL() << "expected a CheckpointError";
  } catch (const CheckpointError& e) {
    EXPECT_STREQ(e.what(),
                 "c.json: cannot resume a different experiment: budget was 400, now 500; program version was 0.1.0, "
                 "now 0.2.0 (resume with the command that started the run)");
  }
}

}  // namespace
}  // namespace safeprio::engine
