#include "spir/util/check.h"

#include <cstdio>
#include <cstdlib>

namespace spir::detail {

void checkFailed(const char* file, int line, const char* what, const std::string& values) {
  const std::string message = std::string(file) + ":" + std::to_string(line) +
                              ": check failed: " + what +
                              (values.empty() ? std::string() : " (" + values + ")") + "\n";
  std::fputs(message.c_str(), stderr);
  std::fflush(stderr);
  std::abort();
}

}  // namespace spir::detail
