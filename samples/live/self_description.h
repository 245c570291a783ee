#pragma once
// What a stock ROS 2 robot says about itself, gathered by the station
// (docs/live-link.md, "Connecting your ROS 2 robot"):
//
//   intrinsics   sensor_msgs/CameraInfo on the camera's camera_info topic
//                (K and D for the raw image), unless --camera-info FILE;
//   camera mount tf2_msgs/TFMessage on /tf_static: the chain from the
//                odometry's child_frame_id (R) to the image's header.frame_id,
//                which ROS takes as the optical frame (REP 103: z forward,
//                x right, y down; spir's C, docs/spec.md §2);
//   robot model  std_msgs/String on /robot_description (a URDF; package://
//                resolved through --package-path), unless --robot FILE.
//
// A file given on the command line wins over its topic. Until every part
// has arrived the station says what it waits for (waitingFor()). A later
// camera_info or /tf_static takes effect for the images that follow; a
// later /robot_description is counted and not applied (the drawn model is
// built once).
//
// Not thread-safe: the station's receiver thread feeds it under its lock.
#include "live/messages.h"

#include <spir/engine/robot_description.h>
#include <spir/raster/camera.h>
#include <spir/raster/robot_model.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace spir::live {

struct SelfDescriptionFiles {
  /// --robot: the model and kinematics (and, from a description YAML, the
  /// camera's intrinsics and mount).
  std::optional<RobotDescription> robot;
  bool robot_gives_camera = false;                  ///< the file is a YAML with a camera
  std::optional<CameraModel> camera;                ///< --camera-info
  std::vector<std::filesystem::path> package_path;  ///< --package-path
  RobotDescription base;  ///< dynamics and limits for a robot known only by its URDF
};

class SelfDescription {
 public:
  explicit SelfDescription(SelfDescriptionFiles files);

  /// Each returns the refusal's reason, or empty when taken.
  std::string onCameraInfo(const sensor_msgs_msg_dds__CameraInfo_& message);
  std::string onTransforms(const tf2_msgs_msg_dds__TFMessage_& message);
  std::string onRobotDescription(const std_msgs_msg_dds__String_& message);
  /// The frames the robot's streams name (odometry child_frame_id, image
  /// header.frame_id); empty names are ignored.
  void noteFrames(const std::string& base_frame, const std::string& camera_frame);

  /// True once the model, the intrinsics and the mount are all known.
  bool complete() const;
  /// What is still missing, as the operator is told it.
  std::vector<std::string> waitingFor() const;
  /// The description and model, once complete (the model is built once;
  /// later calls return the same description and an empty model).
  RobotDescription description() const;
  std::optional<RobotModel> takeModel();

  /// The intrinsics and mount for the image arriving now.
  const CameraModel& camera() const { return *camera_; }
  const Pose3& robotTCamera() const { return *robot_T_camera_; }

  nlohmann::json summary() const;

 private:
  void resolveMount();
  void buildModel();

  SelfDescriptionFiles files_;
  std::optional<CameraModel> camera_;
  std::optional<Pose3> robot_T_camera_;
  std::optional<RobotDescription> robot_;
  std::optional<RobotModel> model_;
  std::string urdf_;  // the /robot_description text, kept until it can be built
  std::string urdf_error_;
  TransformTree transforms_;
  std::string base_frame_ = "base_link";
  std::string camera_frame_;
  std::uint64_t camera_infos_ = 0;
  std::uint64_t camera_changes_ = 0;
  std::uint64_t tf_messages_ = 0;
  std::uint64_t descriptions_ = 0;
  std::uint64_t descriptions_ignored_ = 0;
  std::map<std::string, std::uint64_t> refused_;
  bool model_taken_ = false;
};

}  // namespace spir::live
