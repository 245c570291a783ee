#include "live/wire.h"

#include <sys/resource.h>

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

double processCpuSeconds() {
  rusage usage{};
  if (getrusage(RUSAGE_SELF, &usage) != 0) return 0.0;
  const auto seconds = [](const timeval& t) { return t.tv_sec + 1e-6 * t.tv_usec; };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

}  // namespace spir::live
