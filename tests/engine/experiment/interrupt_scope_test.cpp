#include "safeprio/engine/experiment/interrupt_scope.hpp"

#include <gtest/gtest.h>

#include <csignal>
#include <stdexcept>

namespace safeprio::engine {
namespace {

extern "C" void count_signal(int) {}

TEST(InterruptScope, TheFirstSignalIsStoredAndEndsNothing) {
  for (int signal : {SIGTERM, SIGINT}) {
    const InterruptScope scope;
    EXPECT_EQ(scope.received().load(), 0);
    std::raise(signal);  // would end the test program without the scope
    EXPECT_EQ(scope.received().load(), signal);
  }
}

TEST(InterruptScope, RestoresThePreviousHandlersAndAllowsOneAtATime) {
  struct sigaction mine {};
  mine.sa_handler = count_signal;
  sigemptyset(&mine.sa_mask);
  struct sigaction before {};
  ASSERT_EQ(sigaction(SIGTERM, &mine, &before), 0);
  {
    const InterruptScope scope;
    EXPECT_THROW(InterruptScope{}, std::logic_error);
    struct sigaction during {};
    sigaction(SIGTERM, nullptr, &during);
    EXPECT_NE(during.sa_handler, count_signal);
  }
  struct sigaction after {};
  sigaction(SIGTERM, nullptr, &after);
  EXPECT_EQ(after.sa_handler, count_signal);
  sigaction(SIGTERM, &before, nullptr);
  const InterruptScope again;  // the first one is gone
  EXPECT_EQ(again.received().load(), 0);
}

}  // namespace
}  // namespace safeprio::engine
