#pragma once
// tbb::parallel_for, and what replaces it in ThreadSanitizer builds.
//
// Debian's libtbb is not instrumented: TSan cannot see its hand-offs between
// threads and reports its internals, and every variable a loop body reads, as
// races. Under TSan the loop therefore runs the same pieces a TBB split gives
// on two plain std::threads, whose start and join TSan does see. The bodies
// still run concurrently and unordered, so a race between two tiles is found.

#include <tbb/parallel_for.h>

#if defined(__SANITIZE_THREAD__)
#include <atomic>
#include <thread>
#include <vector>
#endif

namespace spir::detail {

template <class Range, class Body>
void parallelFor(const Range& range, const Body& body) {
#if defined(__SANITIZE_THREAD__)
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
#else
  tbb::parallel_for(range, body);
#endif
}

}  // namespace spir::detail
