#include "spir/engine/robot_description.h"

namespace spir {

RobotDescription defaultRobotDescription() {
  RobotDescription robot;
  robot.name = "spir-ugv";
  // The built-in UGV's shape (UgvShape): body, wheelbase, track, wheels.
  robot.kinematics.type = DriveType::kAckermann;
  robot.kinematics.max_steering = 0.6;
  // A mast camera above the front axle, 1.1 m up, looking 0.2 rad down.
  robot.robot_T_camera =
      poseFromXyzRpy(Eigen::Vector3d(1.0, 0.0, 1.1), Eigen::Vector3d(0.0, 0.2, 0.0)) *
      bodyToOptical();
  return robot;
}

Eigen::Affine3d MeshPlacement::robot_T_file() const {
  Eigen::Matrix3d turn = Eigen::Matrix3d::Identity();
  if (up == UpAxis::kY) {
    // R's x (forward) is the file's +Z, R's y (left) its +X, R's z (up) its +Y.
    turn << 0, 0, 1,  //
        1, 0, 0,      //
        0, 1, 0;
  }
  Eigen::Affine3d t = Eigen::Affine3d::Identity();
  t.linear() = robot_T_mesh.linear() * turn * scale.asDiagonal();
  t.translation() = robot_T_mesh.translation();
  return t;
}

bool MeshPlacement::isIdentity() const {
  return up == UpAxis::kZ && scale == Eigen::Vector3d::Ones() &&
         robot_T_mesh.matrix() == Pose3::Identity().matrix();
}

}  // namespace spir
