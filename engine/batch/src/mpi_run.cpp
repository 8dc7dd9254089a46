#include "safeprio/engine/batch/mpi_run.hpp"

#include "safeprio/engine/batch/rollout_problem.hpp"

#include <csignal>
#include <exception>
#include <iostream>

namespace safeprio::engine {

RankAgreement agree_on_experiment(const RankGroup& ranks, const std::string& load_error, std::uint64_t fingerprint,
                                  int threads) {
  RankAgreement out;
  // Bad input fails on every rank alike; the lowest failing rank says why.
  if (const int failed = ranks.first_failure(load_error.empty()); failed >= 0) {
    out.failed_rank = failed;
    if (ranks.rank() == failed) out.error = load_error;
    return out;
  }
  const bool same = ranks.broadcast(fingerprint) == fingerprint;
  if (const int failed = ranks.first_failure(same); failed >= 0) {
    out.failed_rank = failed;
    if (ranks.rank() == failed)
      out.error = "rank " + std::to_string(failed) +
                  " has another scenario or safeprio version than rank 0 (the scenario, its files and the binary "
                  "must be the same on every machine)";
    return out;
  }
  out.slots = ranks.all_gather(threads);
  return out;
}

int run_worker_rank(const MpiSession& session, const ScenarioModel& model, int threads, int failure_code) {
  const RolloutProblem problem(model);
  std::signal(SIGINT, SIG_IGN);
  std::signal(SIGTERM, SIG_IGN);
  try {
    return serve_batches(session, problem, threads);
  } catch (const std::exception& e) {
    std::cerr << "safeprio: error: rank " << session.rank() << ": " << e.what() << '\n';
    session.abort(failure_code);
  }
}

}  // namespace safeprio::engine
