#pragma once
// Checks of internal invariants (pbrt's CHECK and CHECK_EQ): a broken
// invariant is a bug, not bad input, so it prints where and what, both sides
// of a comparison included, and stops the process. Bad data from outside
// never reaches these: it gets an error value at the boundary.
//
//   SPIR_CHECK(record != nullptr);
//   SPIR_CHECK_EQ(layer.alpha.size(), out.size());   // also _NE, _LT, _LE, _GT, _GE
//
// Active in every build type. Thread-safe (one write to stderr, then abort).

#include <sstream>
#include <string>

namespace spir::detail {

[[noreturn]] void checkFailed(const char* file, int line, const char* what,
                              const std::string& values);

template <class A, class B>
std::string bothSides(const A& a, const B& b) {
  std::ostringstream out;
  out << a << " vs " << b;
  return out.str();
}

}  // namespace spir::detail

#define SPIR_CHECK(condition)         \
  ((condition) ? static_cast<void>(0) \
               : ::spir::detail::checkFailed(__FILE__, __LINE__, #condition, {}))

#define SPIR_CHECK_OP_(a, op, b)                                                   \
  (((a)op(b)) ? static_cast<void>(0)                                               \
              : ::spir::detail::checkFailed(__FILE__, __LINE__, #a " " #op " " #b, \
                                            ::spir::detail::bothSides((a), (b))))

#define SPIR_CHECK_EQ(a, b) SPIR_CHECK_OP_(a, ==, b)
#define SPIR_CHECK_NE(a, b) SPIR_CHECK_OP_(a, !=, b)
#define SPIR_CHECK_LT(a, b) SPIR_CHECK_OP_(a, <, b)
#define SPIR_CHECK_LE(a, b) SPIR_CHECK_OP_(a, <=, b)
#define SPIR_CHECK_GT(a, b) SPIR_CHECK_OP_(a, >, b)
#define SPIR_CHECK_GE(a, b) SPIR_CHECK_OP_(a, >=, b)
