#pragma once
// Checks of internal invariants (pbrt's CHECK and CHECK_EQ): a broken
// invariant is a bug, not bad input, so it prints where and what, both sides
// of a comparison included, and stops the process. Bad data from outside
// never reaches these: it gets an error value at the boundary (InputError,
// spir/util/input_error.h).
//
//   SPIR_CHECK(record != nullptr);
//   SPIR_CHECK_EQ(layer.alpha.size(), out.size());   // also _NE, _LT, _LE, _GT, _GE
//   SPIR_DCHECK_LT(i, n);                            // debug builds only
//
// Each operand is evaluated exactly once, whether the check holds or fails.
// SPIR_CHECK* are active in every build type. SPIR_DCHECK* are active where
// NDEBUG is not defined (Debug builds); in Release they compile to nothing
// and evaluate nothing, though their operands must still compile.
// Thread-safe: one write to stderr, then abort.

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

#define SPIR_CHECK(condition)                                                          \
  do {                                                                                 \
    if (!(condition)) ::spir::detail::checkFailed(__FILE__, __LINE__, #condition, {}); \
  } while (false)

#define SPIR_CHECK_OP_(a, op, b)                                                            \
  do {                                                                                      \
    const auto& spir_check_a_ = (a);                                                        \
    const auto& spir_check_b_ = (b);                                                        \
    if (!(spir_check_a_ op spir_check_b_)) {                                                \
      ::spir::detail::checkFailed(__FILE__, __LINE__, #a " " #op " " #b,                    \
                                  ::spir::detail::bothSides(spir_check_a_, spir_check_b_)); \
    }                                                                                       \
  } while (false)

#define SPIR_CHECK_EQ(a, b) SPIR_CHECK_OP_(a, ==, b)
#define SPIR_CHECK_NE(a, b) SPIR_CHECK_OP_(a, !=, b)
#define SPIR_CHECK_LT(a, b) SPIR_CHECK_OP_(a, <, b)
#define SPIR_CHECK_LE(a, b) SPIR_CHECK_OP_(a, <=, b)
#define SPIR_CHECK_GT(a, b) SPIR_CHECK_OP_(a, >, b)
#define SPIR_CHECK_GE(a, b) SPIR_CHECK_OP_(a, >=, b)

#if defined(NDEBUG)
// Discarded, never evaluated: `if constexpr (false)` still type-checks them.
#define SPIR_DCHECK_DISCARD_(check) \
  do {                              \
    if constexpr (false) check;     \
  } while (false)
#define SPIR_DCHECK(condition) SPIR_DCHECK_DISCARD_(SPIR_CHECK(condition))
#define SPIR_DCHECK_EQ(a, b) SPIR_DCHECK_DISCARD_(SPIR_CHECK_EQ(a, b))
#define SPIR_DCHECK_NE(a, b) SPIR_DCHECK_DISCARD_(SPIR_CHECK_NE(a, b))
#define SPIR_DCHECK_LT(a, b) SPIR_DCHECK_DISCARD_(SPIR_CHECK_LT(a, b))
#define SPIR_DCHECK_LE(a, b) SPIR_DCHECK_DISCARD_(SPIR_CHECK_LE(a, b))
#define SPIR_DCHECK_GT(a, b) SPIR_DCHECK_DISCARD_(SPIR_CHECK_GT(a, b))
#define SPIR_DCHECK_GE(a, b) SPIR_DCHECK_DISCARD_(SPIR_CHECK_GE(a, b))
#else
#define SPIR_DCHECK(condition) SPIR_CHECK(condition)
#define SPIR_DCHECK_EQ(a, b) SPIR_CHECK_EQ(a, b)
#define SPIR_DCHECK_NE(a, b) SPIR_CHECK_NE(a, b)
#define SPIR_DCHECK_LT(a, b) SPIR_CHECK_LT(a, b)
#define SPIR_DCHECK_LE(a, b) SPIR_CHECK_LE(a, b)
#define SPIR_DCHECK_GT(a, b) SPIR_CHECK_GT(a, b)
#define SPIR_DCHECK_GE(a, b) SPIR_CHECK_GE(a, b)
#endif
