#include "replay/display.h"

#include <cstdlib>

namespace spir::samples {

namespace {

bool set(const char* name) {
  const char* value = std::getenv(name);
  return value != nullptr && *value != '\0';
}

}  // namespace

std::string displayRefusal(const std::string& what_else) {
  if (set("DISPLAY") || set("WAYLAND_DISPLAY") || set("QT_QPA_PLATFORM")) return "";
  return "no display to open a window on ($DISPLAY and $WAYLAND_DISPLAY are not set)" +
         (what_else.empty() ? std::string() : "; " + what_else);
}

}  // namespace spir::samples
