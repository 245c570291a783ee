#include "replay/signals.h"

#include <csignal>

namespace spir::samples {
namespace {

volatile std::sig_atomic_t g_stop = 0;

void onSignal(int) {
  g_stop = 1;
}

}  // namespace

std::function<bool()> stopOnSignals() {
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  return [] { return g_stop != 0; };
}

}  // namespace spir::samples
