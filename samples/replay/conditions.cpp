#include "replay/conditions.h"

#include <stdexcept>

namespace spir::samples {

const char* conditionName(Condition c) {
  switch (c) {
    case Condition::kFrontCamera:
      return "A";
    case Condition::kExistingSpir:
      return "B";
    case Condition::kSpir:
      return "C";
    case Condition::kSpirPredict:
      return "D";
  }
  return "?";
}

std::vector<std::string> explain(Condition c) {
  switch (c) {
    case Condition::kFrontCamera:
      return {"You see the robot's front camera as it arrives over the link:",
              "late (about 1.2 s), and a new picture only every 0.7 s."};
    case Condition::kExistingSpir:
      return {"You see the robot drawn into a picture its camera took earlier,",
              "at its latest known position. The picture changes when the robot",
              "is 8 m from where it was taken; the robot shrinks until then."};
    case Condition::kSpir:
      return {"You see the robot drawn into a picture its camera took earlier.",
              "The view zooms to keep the robot the same size, and guide lines",
              "show the front axle's line and the wheels' coming paths."};
    case Condition::kSpirPredict:
      return {"As in C (zoom and guide lines), but the robot is drawn where it",
              "is predicted to be now, from your commands; its last known",
              "position shows as a faint ghost."};
  }
  return {};
}

const char* describe(Condition c) {
  switch (c) {
    case Condition::kFrontCamera:
      return "A front camera";
    case Condition::kExistingSpir:
      return "B existing SPIR";
    case Condition::kSpir:
      return "C SPIR, zoom and lines";
    case Condition::kSpirPredict:
      return "D SPIR with prediction";
  }
  return "?";
}

std::optional<Condition> conditionNamed(std::string_view name) {
  for (Condition c : kConditions) {
    if (name == conditionName(c)) return c;
  }
  return std::nullopt;
}

Condition conditionFromName(std::string_view name, std::string_view what) {
  if (const std::optional<Condition> c = conditionNamed(name)) return *c;
  throw std::invalid_argument(std::string(what) + ": unknown condition '" + std::string(name) +
                              "' (known: A, B, C, D)");
}

ViewSettings conditionView(Condition c) {
  if (c == Condition::kFrontCamera) {
    throw std::invalid_argument("condition A (the front camera) is not an engine view");
  }
  ViewSettings v;
  if (c == Condition::kExistingSpir) {
    v.selection = SelectionRule::kDistanceThreshold;
    v.zoom.mode = ZoomMode::kOff;
    v.guide_lines = false;
    v.shadow = 0.0f;  // as SPIR existed: the robot over the picture, nothing added
    return v;
  }
  v.selection = SelectionRule::kInView;
  v.zoom.mode = ZoomMode::kRobotCentred;
  v.guide_lines = true;
  if (c == Condition::kSpirPredict) {
    v.prediction.mode = PredictionMode::kCommands;
    v.ghost.enabled = true;
  }
  return v;
}

const char* paperLink(Condition c) {
  return c == Condition::kFrontCamera ? "paper-front" : "paper-spir";
}

std::optional<LegacyPreset> legacyPreset(std::string_view name) {
  if (name == "paper-front") return LegacyPreset{Condition::kFrontCamera, "paper-front"};
  if (name == "existing-spir") return LegacyPreset{Condition::kExistingSpir, "paper-spir"};
  if (name == "paper-spir") return LegacyPreset{Condition::kSpir, "paper-spir"};
  if (name == "spir-predict") return LegacyPreset{Condition::kSpirPredict, "paper-spir"};
  if (name == "ideal") return LegacyPreset{Condition::kSpir, "ideal"};
  return std::nullopt;
}

}  // namespace spir::samples
