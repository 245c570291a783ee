#pragma once
// SIGINT and SIGTERM as a stop request for the programs' loops
// (spir_robot, spir_station, spir_sim): they finish the frame or tick under way and
// write their outputs (spir_sim removes its unfinished one).
#include <functional>

namespace spir::samples {

/// Installs handlers for SIGINT and SIGTERM; the function returned says
/// whether one has come. Call once, from main; the function is safe to call
/// from any thread.
std::function<bool()> stopOnSignals();

}  // namespace spir::samples
