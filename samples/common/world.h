#pragma once
// The driving-school world as meshes, drawn by the raster library's one ray
// caster (the same that draws the robot): grass, a 4 m asphalt road along the
// course's centre line, dashed centre markings and cones at the road edge.
// World frame W: z up, metres.

#include "course.h"

#include <spir/raster/compositor.h>

namespace spir::samples {

/// The world as a model whose frame is W.
RobotModel drivingSchoolWorld(const Course& course);

/// Renders what a camera at world_T_camera sees of the world, over a sky.
/// `scratch` is reused frame after frame; the result is CV_8UC3 BGR.
void renderWorld(const RayCaster& world, const CameraModel& camera,
                 const Eigen::Isometry3d& world_T_camera, RobotLayer& scratch, cv::Mat& out);

}  // namespace spir::samples
