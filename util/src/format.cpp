#include "spir/util/format.h"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace spir {

std::string formatFixed(double value, int decimals) {
  if (std::isnan(value)) return "";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char text[400];  // DBL_MAX in fixed notation has 309 digits
  std::snprintf(text, sizeof text, "%.*f", decimals, value);
  return text;
}

std::string formatExact(double value) {
  if (!std::isfinite(value)) return formatFixed(value, 0);
  char text[32];
  const auto result = std::to_chars(text, text + sizeof text, value);
  return std::string(text, result.ptr);
}

}  // namespace spir
