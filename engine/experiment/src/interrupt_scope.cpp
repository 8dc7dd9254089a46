#include "safeprio/engine/experiment/interrupt_scope.hpp"

#include <stdexcept>

namespace safeprio::engine {
namespace {

// The signal handler may only touch a lock-free atomic.
std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free);
std::atomic<bool> g_active{false};

extern "C" void on_interrupt(int signal) { g_signal.store(signal); }

}  // namespace

InterruptScope::InterruptScope() {
  if (g_active.exchange(true)) throw std::logic_error("InterruptScope: one at a time");
  g_signal.store(0);
  struct sigaction action {};
  action.sa_handler = on_interrupt;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESETHAND;
  sigaction(SIGINT, &action, &old_int_);
  sigaction(SIGTERM, &action, &old_term_);
}

InterruptScope::~InterruptScope() {
  sigaction(SIGINT, &old_int_, nullptr);
  sigaction(SIGTERM, &old_term_, nullptr);
  g_active.store(false);
}

const std::atomic<int>& InterruptScope::received() const { return g_signal; }

}  // namespace safeprio::engine
