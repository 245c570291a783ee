// The robot description parser (config.h layout, the dynamics block
// included). Properties: a refusal is a std::runtime_error or
// std::invalid_argument, and a description it accepts writes out as YAML
// that parses back to the same YAML.
#include "fuzz_support.h"

#include <spir/engine/config.h>

#include <stdexcept>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace spir;
  const std::string text = fuzz::asText({data, size});
  // camera_info files named by the input are read relative to this folder;
  // it is empty, so they are missing (or absolute paths, read as any would be).
  const std::filesystem::path base = fuzz::scratchDir();
  std::optional<RobotDescription> robot;
  try {
    robot = parseRobotDescription(text, "fuzz", base);
  } catch (const std::runtime_error&) {
    return 0;
  } catch (const std::invalid_argument&) {
    return 0;
  }
  const std::string yaml = toRobotDescriptionYaml(*robot);
  std::string again;
  try {
    again = toRobotDescriptionYaml(parseRobotDescription(yaml, "round trip", base));
  } catch (const std::exception& error) {
    fuzz::fail(std::string("an accepted description does not read back: ") + error.what() + "\n" + yaml);
  }
  if (again != yaml) fuzz::fail("robot description round trip changed\n" + yaml + "into\n" + again);
  return 0;
}
