#include "live/wire.h"

#include <spir/engine/config.h>
#include <spir/log/link_scenario.h>

#include <cstdlib>
#include <filesystem>
#include <stdexcept>

namespace spir::live {

LinkSettings liveLink(const std::string& preset_or_file) {
  return linkNamed(preset_or_file).link;
}

std::uint32_t domainId(const std::optional<std::uint32_t>& option) {
  if (option) return *option;
  if (const char* env = std::getenv("ROS_DOMAIN_ID"); env && *env) {
    char* end = nullptr;
    const unsigned long id = std::strtoul(env, &end, 10);
    if (*end != '\0' || id > 232) {
      throw std::invalid_argument(std::string("ROS_DOMAIN_ID '") + env + "': expected 0..232");
    }
    return static_cast<std::uint32_t>(id);
  }
  return 0;
}

}  // namespace spir::live
