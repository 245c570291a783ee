#pragma once
// Background selection: which past image record to show (docs/spec.md §3).
//
// A policy looks at the store, the robot's current pose and the background
// now on screen, and answers with a record and how it came to it. Policies
// are deterministic (same inputs, same answer), hold no mutable state (the
// background on screen is an input, so hysteresis needs no hidden memory) and
// are safe to call from several threads at once.
//
// Every policy answers kNone for an empty store. When no record qualifies it
// falls back to the newest record and says so (kFallback), so the display can
// warn that the robot may not be in view.

#include "spir/engine/pose.h"
#include "spir/engine/record_store.h"
#include "spir/engine/time.h"

#include <Eigen/Geometry>

#include <optional>
#include <string_view>

namespace spir {

enum class SelectionKind {
  kNone,      ///< the store is empty
  kKept,      ///< the background on screen stays
  kSwitched,  ///< a different record qualifies better
  kFallback,  ///< nothing qualifies: the newest record, flagged
};
const char* toString(SelectionKind kind);

struct Selection {
  RecordPtr record;  ///< null only for kNone
  SelectionKind kind = SelectionKind::kNone;
  bool fallback() const { return kind == SelectionKind::kFallback; }
};

struct SelectionRequest {
  const RecordStore& store;
  Pose3 world_T_robot;              ///< the robot's current pose (where the CG robot is drawn)
  RobotTime now;                    ///< stamp of that pose, for freshness
  std::optional<RecordId> current;  ///< the background on screen, if any
};

/// Where the robot's body is as seen from a record's camera.
struct RobotInView {
  bool in_front = false;         ///< every body-box corner lies in front of the camera
  bool inside = false;           ///< ...and projects inside the image shrunk by the margin
  double ground_distance = 0.0;  ///< m, camera centre to robot origin in the ground plane
};

/// Projects the 8 corners of the robot's body box (frame R, at world_T_robot)
/// into the record's camera. margin_px shrinks the image on every side.
RobotInView robotInView(const PastImageRecord& record, const Pose3& world_T_robot,
                        const Eigen::AlignedBox3d& body, double margin_px);

class SelectionPolicy {
 public:
  virtual ~SelectionPolicy() = default;
  virtual Selection select(const SelectionRequest& request) const = 0;
  virtual std::string_view name() const = 0;
};

/// The paper's rule: keep the background until the robot is farther than D
/// (ground-plane distance between its current position and its position at
/// the background's capture) and then switch to the newest record. A record
/// from which the robot is behind the camera is never chosen: the current one
/// is then dropped, and the newest one is taken only if the robot is in front
/// of it (else the current one is kept if it still qualifies, else fallback).
class DistanceThresholdPolicy final : public SelectionPolicy {
 public:
  /// threshold in metres (> 0); body is the robot's body box in R.
  DistanceThresholdPolicy(double threshold, const Eigen::AlignedBox3d& body);
  Selection select(const SelectionRequest& request) const override;
  std::string_view name() const override { return "distance"; }

 private:
  double threshold_;
  Eigen::AlignedBox3d body_;
};

/// Chooses the record from which the whole robot lies inside the image with a
/// margin, with the camera nearest a target distance behind it, preferring
/// newer records; keeps the current background while it qualifies and is not
/// worse than the best by more than the hysteresis. Candidates come from the
/// store's grid index around the ideal viewpoint (widened to max_distance
/// around the robot when none there qualifies), never from a full scan.
/// When none qualifies, the fallback keeps the background on screen while
/// the whole robot is in front of it and it is farther from the robot than
/// the newest record (less zoom below 1 needed); else it is the newest.
class InViewPolicy final : public SelectionPolicy {
 public:
  struct Options {
    double margin_px = 8.0;           ///< the robot must stay this far inside the image
    double target_distance = 6.0;     ///< m, preferred camera-to-robot ground distance
    double min_distance = 1.0;        ///< m, closer cameras do not qualify
    double max_distance = 20.0;       ///< m, farther cameras do not qualify
    double age_weight = 0.02;         ///< cost per second of age (distance cost is relative)
    double hysteresis = 0.2;          ///< cost a better record must beat the current one by
    std::size_t newest_per_cell = 8;  ///< candidates taken from each index cell
  };
  /// Throws std::invalid_argument for inconsistent options.
  InViewPolicy(const Eigen::AlignedBox3d& body, const Options& options);
  explicit InViewPolicy(const Eigen::AlignedBox3d& body);
  Selection select(const SelectionRequest& request) const override;
  std::string_view name() const override { return "in-view"; }

  /// The cost of a record (lower is better), or nullopt if it does not
  /// qualify. Exposed for tests and for tuning displays.
  std::optional<double> cost(const PastImageRecord& record, const Pose3& world_T_robot,
                             RobotTime now) const;

 private:
  Selection fallback(const SelectionRequest& request) const;

  Eigen::AlignedBox3d body_;
  Options options_;
};

}  // namespace spir
