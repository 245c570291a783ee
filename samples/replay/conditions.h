#pragma once
// The study's display conditions, one name each. A condition is named by its
// letter, A to D, in code (Condition), on every command line (--condition),
// in protocols, trials.csv, summary.json and output folders:
//
//   A  the delayed front camera, the paper's baseline (not the engine's view)
//   B  existing SPIR: distance-threshold backgrounds, no zoom, no lines
//   C  SPIR with zoom and guide lines, as the paper proposes
//   D  C with the pose predicted from the operator's commands, and the ghost
//      (spir's closed loop, docs/spec.md §9)
//
// Links are named apart from conditions: the link presets are "paper-front"
// and "paper-spir" (the paper's two link settings, docs/spec.md §7) and
// "ideal" (log/link_model.h). The paper pairs A with paper-front and B, C, D
// with paper-spir (paperLink).
//
// Up to 0.2.0 the programs named views by presets that looked like link
// names; those names are still read, with a warning (legacyPreset), and go in
// 0.3.0. spir_replay's conditions, the study's and spir_station's views all
// come from here. Pure functions; thread-safe.

#include <spir/engine/engine.h>

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace spir::samples {

enum class Condition {
  kFrontCamera,   ///< A
  kExistingSpir,  ///< B
  kSpir,          ///< C
  kSpirPredict,   ///< D
};

inline constexpr std::array<Condition, 4> kConditions = {
    Condition::kFrontCamera, Condition::kExistingSpir, Condition::kSpir, Condition::kSpirPredict};

/// "A", "B", "C" or "D".
const char* conditionName(Condition c);
/// The letter and what it shows, for tables and the HUD ("C SPIR, zoom and
/// lines").
const char* describe(Condition c);
/// What the condition shows, in an operator's words, a line each (the
/// study's instruction screen and its report).
std::vector<std::string> explain(Condition c);
/// The condition a name ("A".."D", as written) gives; nullopt for any other.
std::optional<Condition> conditionNamed(std::string_view name);
/// Like conditionNamed, but throws std::invalid_argument naming the known
/// letters (and `what`, e.g. "--condition") for any other name.
Condition conditionFromName(std::string_view name, std::string_view what = "condition");

/// The engine's view for B, C or D: its link label empty (the caller names
/// the link), the other settings the engine's defaults. Throws
/// std::invalid_argument for A, which the engine does not draw.
ViewSettings conditionView(Condition c);

/// The link preset the paper pairs with a condition: "paper-front" for A,
/// "paper-spir" for the others.
const char* paperLink(Condition c);

/// A name from before 0.2.0, which gave a condition and a link in one:
/// "paper-front" (A over paper-front), "existing-spir" (B), "paper-spir" (C),
/// "spir-predict" (D, each over paper-spir) and "ideal" (C over the ideal
/// link); nullopt for any other name.
struct LegacyPreset {
  Condition condition;
  std::string link;
};
std::optional<LegacyPreset> legacyPreset(std::string_view name);

}  // namespace spir::samples
