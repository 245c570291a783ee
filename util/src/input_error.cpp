#include "spir/util/input_error.h"

namespace spir {
namespace {

std::string describe(const std::string& source, int line, const std::string& key,
                     const std::string& problem) {
  // Appended piece by piece (GCC 12 warns falsely on "literal" + string&&).
  std::string text = source;
  if (line > 0) text.append(":").append(std::to_string(line));
  if (!text.empty()) text.append(": ");
  if (!key.empty()) text.append(key).append(": ");
  return text.append(problem);
}

}  // namespace

InputError::InputError(std::string source, int line, std::string key, const std::string& problem)
    : std::runtime_error(describe(source, line, key, problem)),
      source_(std::move(source)),
      line_(line),
      key_(std::move(key)),
      problem_(problem) {}

}  // namespace spir
