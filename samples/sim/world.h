#pragma once
// The driving-school world as meshes, drawn by the raster library's one ray
// caster (the same that draws the robot): a 120 m x 80 m textured grass area,
// a 4 m textured asphalt road along the course's centre line with solid edge
// and dashed centre markings, cones and posts beside the road and a few
// buildings, for depth cues.
// World frame W: z up, metres.

#include "sim/course.h"

#include <spir/raster/compositor.h>

namespace spir::samples {

/// The world as a model whose frame is W.
RobotModel drivingSchoolWorld(const Course& course);

/// Renders what a camera at world_T_camera sees of the world, over a sky.
/// `scratch` is reused frame after frame; the result is CV_8UC3 BGR.
void renderWorld(const RayCaster& world, const CameraModel& camera,
                 const Eigen::Isometry3d& world_T_camera, RobotLayer& scratch, cv::Mat& out);

}  // namespace spir::samples
