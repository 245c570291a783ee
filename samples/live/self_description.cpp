#include "live/self_description.h"

#include <spir/engine/robot_file.h>

#include <cstring>

namespace spir::live {

SelfDescription::SelfDescription(SelfDescriptionFiles files) : files_(std::move(files)) {
  if (files_.robot) {
    robot_ = files_.robot;
    model_ = robotModelFor(*robot_);
    if (files_.robot_gives_camera && robot_->camera) {
      camera_ = robot_->camera;
      robot_T_camera_ = robot_->robot_T_camera;
    }
  }
  if (files_.camera) camera_ = files_.camera;
}

std::string SelfDescription::onCameraInfo(const sensor_msgs_msg_dds__CameraInfo_& message) {
  ++camera_infos_;
  const Decoded<CameraModel> d = decodeCameraInfo(message);
  if (!d.value) {
    ++refused_[d.refused];
    return d.refused;
  }
  if (message.header.frame_id && *message.header.frame_id && camera_frame_.empty()) {
    noteFrames({}, message.header.frame_id);
  }
  if (files_.camera || (files_.robot && files_.robot_gives_camera)) return {};  // files win
  if (camera_ && !(*camera_ == *d.value)) ++camera_changes_;
  camera_ = d.value;
  return {};
}

std::string SelfDescription::onTransforms(const tf2_msgs_msg_dds__TFMessage_& message) {
  ++tf_messages_;
  const int bad = transforms_.add(message);
  if (bad > 0) refused_["bad_transform"] += static_cast<std::uint64_t>(bad);
  resolveMount();
  return bad > 0 ? "bad_transform" : "";
}

std::string SelfDescription::onRobotDescription(const std_msgs_msg_dds__String_& message) {
  ++descriptions_;
  const std::size_t size = message.data ? std::strlen(message.data) : 0;
  if (size > kMaxUrdfBytes) {
    ++refused_["urdf_too_large"];
    return "urdf_too_large";
  }
  if (files_.robot || model_taken_) {
    ++descriptions_ignored_;
    return {};
  }
  urdf_.assign(message.data ? message.data : "", size);
  buildModel();
  if (!urdf_error_.empty()) {
    ++refused_["bad_urdf"];
    return "bad_urdf";
  }
  return {};
}

void SelfDescription::noteFrames(const std::string& base_frame, const std::string& camera_frame) {
  bool changed = false;
  if (!base_frame.empty() && base_frame != base_frame_) {
    base_frame_ = base_frame;
    changed = true;
  }
  if (!camera_frame.empty() && camera_frame != camera_frame_) {
    camera_frame_ = camera_frame;
    changed = true;
  }
  if (!changed) return;
  resolveMount();
  if (!urdf_.empty() && !model_taken_) buildModel();  // R is the odometry's frame
}

void SelfDescription::resolveMount() {
  if (camera_frame_.empty() || (files_.robot_gives_camera && files_.robot)) return;
  if (const std::optional<Pose3> p = transforms_.lookup(base_frame_, camera_frame_)) {
    robot_T_camera_ = p;
  }
}

void SelfDescription::buildModel() {
  try {
    // R is the odometry's child frame when the URDF has such a link.
    RobotFromUrdf r = robotFromUrdfText(urdf_, "/robot_description", files_.package_path,
                                        files_.base, base_frame_);
    robot_ = std::move(r.description);
    model_ = std::move(r.model);
    urdf_error_.clear();
  } catch (const std::exception& e) {
    urdf_error_ = e.what();
  }
}

bool SelfDescription::complete() const {
  return model_.has_value() && robot_ && camera_ && robot_T_camera_;
}

std::vector<std::string> SelfDescription::waitingFor() const {
  std::vector<std::string> out;
  if (!camera_) out.push_back("camera_info (the camera's intrinsics)");
  if (!robot_T_camera_) {
    out.push_back(camera_frame_.empty()
                      ? std::string("an image or camera_info naming the camera's frame")
                      : "/tf_static: " + base_frame_ + " -> " + camera_frame_);
  }
  if (!model_) {
    out.push_back(urdf_error_.empty() ? std::string("/robot_description (the URDF)")
                                      : "/robot_description: " + urdf_error_);
  }
  return out;
}

RobotDescription SelfDescription::description() const {
  RobotDescription d = *robot_;
  d.camera = camera_;
  d.robot_T_camera = *robot_T_camera_;
  return d;
}

std::optional<RobotModel> SelfDescription::takeModel() {
  if (!complete() || model_taken_) return std::nullopt;
  model_taken_ = true;
  return std::move(model_);
}

nlohmann::json SelfDescription::summary() const {
  nlohmann::json j;
  j["complete"] = model_taken_ || complete();
  j["waiting_for"] = waitingFor();
  j["base_frame"] = base_frame_;
  j["camera_frame"] = camera_frame_;
  j["camera_info"] = {{"received", camera_infos_},
                      {"changes", camera_changes_},
                      {"source", files_.camera ? "file" : "topic"}};
  if (camera_) {
    j["camera_info"]["current"] = {{"width", camera_->width()},
                                   {"height", camera_->height()},
                                   {"fx", camera_->fx()},
                                   {"fy", camera_->fy()},
                                   {"cx", camera_->cx()},
                                   {"cy", camera_->cy()},
                                   {"distortion_model", toString(camera_->distortion().model)}};
  }
  j["tf_static"] = {{"messages", tf_messages_}, {"frames", transforms_.size()}};
  if (robot_T_camera_) {
    const Eigen::Vector3d t = robot_T_camera_->translation();
    j["tf_static"]["robot_T_camera_xyz"] = {t.x(), t.y(), t.z()};
  }
  j["robot_description"] = {{"received", descriptions_},
                            {"ignored", descriptions_ignored_},
                            {"source", files_.robot ? "file" : "topic"}};
  if (robot_) {
    j["robot_description"]["drive"] =
        robot_->kinematics.type == DriveType::kAckermann ? "ackermann" : "skid_steer";
  }
  j["refused"] = refused_;
  return j;
}

}  // namespace spir::live
