// The happens-before edges of a TBB fork and join, told to ThreadSanitizer.
// The system's oneTBB is not instrumented, so TSan sees neither that a task
// starts after what its spawning thread did before the parallel call (fork),
// nor that the caller continues after what every task did (join), and reports
// both as races. Wrapping each task body and calling join() after the parallel
// call adds exactly these two edges; tasks get no edge to one another, so a
// race between two concurrent tasks is still reported. Without TSan the
// wrapper is the body itself and join() does nothing.
//
//   ForkJoin edges;
//   tbb::parallel_for(0, n, edges.task([&](int i) { out[i] = f(i); }));
//   edges.join();
#pragma once

#include <utility>

#if defined(__SANITIZE_THREAD__)
#define SAFEPRIO_TSAN 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define SAFEPRIO_TSAN 1
#endif
#endif
#ifdef SAFEPRIO_TSAN
#include <sanitizer/tsan_interface.h>
#endif

namespace safeprio::optimize {

class ForkJoin {
 public:
  /// The body to hand to TBB; call it where the parallel call is made (its
  /// fork edge covers what this thread did before).
  template <class Body>
  decltype(auto) task(Body&& body) {
#ifdef SAFEPRIO_TSAN
    __tsan_release(&fork_);
    return [this, &body](auto&&... args) {
      __tsan_acquire(&fork_);
      struct Done {
        ForkJoin* edges;
        ~Done() { __tsan_release(&edges->join_); }
      } done{this};
      body(std::forward<decltype(args)>(args)...);
    };
#else
    return std::forward<Body>(body);
#endif
  }

  /// After the parallel call returned: everything the tasks did is visible.
  void join() {
#ifdef SAFEPRIO_TSAN
    __tsan_acquire(&join_);
#endif
  }

 private:
#ifdef SAFEPRIO_TSAN
  char fork_ = 0;  ///< only their addresses matter
  char join_ = 0;
#endif
};

}  // namespace safeprio::optimize
