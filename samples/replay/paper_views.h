// The study's display conditions, as the engine's view: B and C as the
// paper compared them (docs/spec.md §7), and D, the closed loop's (section
// 9). A, the delayed front camera, is not drawn by the engine. spir_replay's
// presets, the study's conditions and spir_station's presets all take their
// views from here.
#pragma once

#include <spir/engine/engine.h>

#include <optional>
#include <string>

namespace spir::samples {

enum class PaperView {
  kExistingSpir,  ///< B: distance-threshold backgrounds, no zoom, no lines
  kSpir,          ///< C: in-view backgrounds, robot-centred zoom, guide lines
  kSpirPredict,   ///< D: C with the pose predicted from the commands, and the ghost
};

/// The view for a condition. Its link label is empty (the caller names the
/// link); the other settings are the engine's defaults.
ViewSettings paperView(PaperView view);

/// The presets' names for them: "existing-spir", "paper-spir" and
/// "spir-predict"; nullopt for any other name.
std::optional<PaperView> paperViewNamed(const std::string& preset);

}  // namespace spir::samples
