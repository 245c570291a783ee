#include "spir/engine/selection.h"

#include <cmath>
#include <stdexcept>

namespace spir {

const char* toString(SelectionKind kind) {
  switch (kind) {
    case SelectionKind::kNone:
      return "none";
    case SelectionKind::kKept:
      return "kept";
    case SelectionKind::kSwitched:
      return "switched";
    case SelectionKind::kFallback:
      return "fallback (robot may be out of view)";
  }
  return "unknown";
}

RobotInView robotInView(const PastImageRecord& record, const Pose3& world_T_robot,
                        const Eigen::AlignedBox3d& body, double margin_px) {
  RobotInView view;
  const Pose3 camera_T_robot = record.world_T_camera().inverse() * world_T_robot;
  view.ground_distance =
      (world_T_robot.translation() - record.world_T_camera().translation()).head<2>().norm();
  const BoxProjection box = record.camera.projectBox(body, camera_T_robot, 0.05);
  view.in_front = box.allInFront();
  // The image is a rectangle: the corners lie in it when their bounds do.
  view.inside = view.in_front && record.camera.contains(box.pixels.min(), margin_px) &&
                record.camera.contains(box.pixels.max(), margin_px);
  return view;
}

namespace {

Selection fallbackToNewest(const RecordStore& store) {
  RecordPtr newest = store.newest();
  if (!newest) return {};
  return {std::move(newest), SelectionKind::kFallback};
}

double groundDistance(const Pose3& a, const Pose3& b) {
  return (a.translation() - b.translation()).head<2>().norm();
}

}  // namespace

DistanceThresholdPolicy::DistanceThresholdPolicy(double threshold, const Eigen::AlignedBox3d& body)
    : threshold_(threshold), body_(body) {
  if (!(threshold > 0.0) || !std::isfinite(threshold)) {
    throw std::invalid_argument("DistanceThresholdPolicy: threshold must be a positive number");
  }
}

Selection DistanceThresholdPolicy::select(const SelectionRequest& request) const {
  const RecordPtr newest = request.store.newest();
  if (!newest) return {};
  const auto qualifies = [&](const PastImageRecord& record) {
    return robotInView(record, request.world_T_robot, body_, 0.0).in_front;
  };
  const RecordPtr current = request.current ? request.store.find(*request.current) : nullptr;
  const bool current_ok = current && qualifies(*current);
  if (current_ok && groundDistance(current->world_T_robot, request.world_T_robot) <= threshold_) {
    return {current, SelectionKind::kKept};
  }
  if (qualifies(*newest)) {
    return {newest, newest == current ? SelectionKind::kKept : SelectionKind::kSwitched};
  }
  if (current_ok) return {current, SelectionKind::kKept};
  return fallbackToNewest(request.store);
}

InViewPolicy::InViewPolicy(const Eigen::AlignedBox3d& body) : InViewPolicy(body, Options{}) {}

InViewPolicy::InViewPolicy(const Eigen::AlignedBox3d& body, const Options& options)
    : body_(body), options_(options) {
  const Options& o = options;
  if (!(o.min_distance >= 0.0 && o.min_distance <= o.target_distance &&
        o.target_distance <= o.max_distance && o.target_distance > 0.0) ||
      !(o.margin_px >= 0.0) || !(o.age_weight >= 0.0) || !(o.hysteresis >= 0.0) ||
      o.newest_per_cell == 0) {
    throw std::invalid_argument(
        "InViewPolicy: need 0 <= min_distance <= target_distance <= max_distance, "
        "target_distance > 0, non-negative margin, age weight and hysteresis, "
        "newest_per_cell > 0");
  }
}

std::optional<double> InViewPolicy::cost(const PastImageRecord& record, const Pose3& world_T_robot,
                                         RobotTime now) const {
  const RobotInView view = robotInView(record, world_T_robot, body_, options_.margin_px);
  if (!view.inside || view.ground_distance < options_.min_distance ||
      view.ground_distance > options_.max_distance) {
    return std::nullopt;
  }
  const double age = std::max(0.0, (now - record.stamp).count());
  return std::abs(view.ground_distance - options_.target_distance) / options_.target_distance +
         options_.age_weight * age;
}

Selection InViewPolicy::select(const SelectionRequest& request) const {
  if (request.store.size() == 0) return {};
  // The ideal viewpoint: target distance behind the robot along its heading.
  const Eigen::Vector2d robot = request.world_T_robot.translation().head<2>();
  const double yaw = yawOf(request.world_T_robot);
  const Eigen::Vector2d ideal =
      robot - options_.target_distance * Eigen::Vector2d(std::cos(yaw), std::sin(yaw));
  // A disc of twice the target distance around the ideal point holds every
  // camera within the target distance of the robot, whatever its direction.
  // Only if none of those qualifies (a tight corner, say) is the search
  // widened to every camera within max_distance of the robot.
  RecordPtr best;
  double best_cost = 0.0;
  const auto better = [&](const RecordPtr& r, double c) {
    if (!best) return true;
    if (c != best_cost) return c < best_cost;
    if (r->stamp != best->stamp) return r->stamp > best->stamp;  // newer wins ties
    return r->id > best->id;
  };
  const auto consider = [&](const std::vector<RecordPtr>& candidates) {
    for (const RecordPtr& r : candidates) {
      if (const auto c = cost(*r, request.world_T_robot, request.now); c && better(r, *c)) {
        best = r;
        best_cost = *c;
      }
    }
  };
  consider(request.store.near(ideal, 2.0 * options_.target_distance, options_.newest_per_cell));
  if (!best && options_.max_distance > options_.target_distance) {
    consider(request.store.near(robot, options_.max_distance, options_.newest_per_cell));
  }
  if (request.current) {
    if (const RecordPtr current = request.store.find(*request.current)) {
      if (const auto c = cost(*current, request.world_T_robot, request.now)) {
        if (!best || *c <= best_cost + options_.hysteresis) {
          return {current, SelectionKind::kKept};
        }
      }
    }
  }
  if (best) {
    return {best, request.current && best->id == *request.current ? SelectionKind::kKept
                                                                  : SelectionKind::kSwitched};
  }
  return fallback(request);
}

Selection InViewPolicy::fallback(const SelectionRequest& request) const {
  // Nothing qualifies (the drive's first seconds, say, with every camera
  // right at the robot). The background on screen stays, flagged, while
  // the whole robot is in front of it and it stands farther from the robot
  // than the newest record: the zoom then widens the view past the image
  // less than the newer, nearer camera would need.
  Selection newest = fallbackToNewest(request.store);
  if (!request.current || !newest.record || newest.record->id == *request.current) return newest;
  const RecordPtr current = request.store.find(*request.current);
  if (!current) return newest;
  const RobotInView kept = robotInView(*current, request.world_T_robot, body_, options_.margin_px);
  const RobotInView next =
      robotInView(*newest.record, request.world_T_robot, body_, options_.margin_px);
  if (kept.in_front && kept.ground_distance > next.ground_distance) {
    return {current, SelectionKind::kFallback};
  }
  return newest;
}

}  // namespace spir
