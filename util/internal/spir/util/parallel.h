#pragma once
// spir's parallel loops, and the one policy for ThreadSanitizer builds.
//
// Debian's libtbb is not instrumented: TSan cannot see its hand-offs between
// threads and reports its internals, and every variable a task reads, as
// races. Under TSan (kThreadSanitizer) spir therefore runs what it would
// hand to TBB on plain std::threads, whose start and join TSan does see:
//   * parallelFor runs the pieces a TBB split gives on two threads, still
//     concurrently and unordered, so a race between two tiles is found;
//   * parallelInvoke runs its two tasks one after the other;
//   * FrameSource runs its pipeline on two threads of its own, and the ray
//     caster asks Embree for one thread (they test kThreadSanitizer).
// Everywhere else these are TBB's own calls.
//
// Internal to spir's libraries (not installed): it names TBB, which stays
// out of every public header.

#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <atomic>
#include <thread>
#include <vector>

namespace spir::detail {

#if defined(__SANITIZE_THREAD__)
inline constexpr bool kThreadSanitizer = true;
#else
inline constexpr bool kThreadSanitizer = false;
#endif

template <class Range, class Body>
void parallelForOnThreads(const Range& range, const Body& body) {
  std::vector<Range> pieces{range};
  for (std::size_t i = 0; i < pieces.size() && pieces.size() < 32;) {
    if (!pieces[i].is_divisible()) {
      ++i;
      continue;
    }
    Range first = pieces[i];
    Range second(first, tbb::split());
    pieces[i] = first;
    pieces.push_back(second);
  }
  std::atomic<std::size_t> next{0};
  const auto work = [&] {
    for (std::size_t i = next++; i < pieces.size(); i = next++) body(pieces[i]);
  };
  std::thread helper(work);
  work();
  helper.join();
}

/// tbb::parallel_for(range, body), or its TSan stand-in.
template <class Range, class Body>
void parallelFor(const Range& range, const Body& body) {
  if constexpr (kThreadSanitizer) {
    parallelForOnThreads(range, body);
  } else {
    tbb::parallel_for(range, body);
  }
}

/// tbb::parallel_invoke(a, b), or a() then b() under TSan.
template <class A, class B>
void parallelInvoke(const A& a, const B& b) {
  if constexpr (kThreadSanitizer) {
    a();
    b();
  } else {
    tbb::parallel_invoke(a, b);
  }
}

}  // namespace spir::detail
