#pragma once
// A soft contact shadow: what grounds a CG robot drawn over a photograph.
//
// The light is a sky: uniform over the upper hemisphere, cosine-weighted.
// Once, when the shadow is made, Embree occlusion rays (RayCaster::
// skyOcclusion) measure for a grid of points on R's ground plane (z = 0)
// the share of that sky the model hides; the grid covers the model's
// footprint and a margin around it, and fades to nothing over the margin's
// outer third, so the shadow has no edge. Each frame, every output pixel
// whose ray meets the ground inside the grid is darkened by strength times
// that share (bilinear in the grid); no other pixel is touched. A pinhole
// camera walks each row's ground point incrementally (a division a pixel);
// a distorted one unprojects each pixel.
//
// The robot's own pixels are darkened too, under it: the compositor lays
// the robot over them afterwards. The ground is taken to be flat and where
// the photograph shows it; a wall behind the robot inside the margin would
// be darkened as if it were ground.
//
// Thread safety: a ContactShadow is immutable once made; apply() may run on
// several threads at once with their own images.

#include "spir/raster/camera.h"
#include "spir/raster/ray_caster.h"

#include <Eigen/Geometry>
#include <opencv2/core/mat.hpp>

#include <array>
#include <optional>

namespace spir {

struct ContactShadowSettings {
  double cell = 0.03;  ///< m, the grid's spacing
  /// m, the margin around the footprint; <= 0: half the model's height, at least 0.2 m
  double reach = 0.0;
  int rays = 48;  ///< occlusion rays a grid point, >= 1
};

class ContactShadow {
 public:
  /// No shadow: apply() changes nothing.
  ContactShadow() = default;
  /// Measures the grid for the caster's model at its current part
  /// transforms (tens of milliseconds for the Husky at the defaults). Throws
  /// std::invalid_argument for a cell outside [0.005, 1] m or rays < 1, and
  /// RasterError from Embree.
  ContactShadow(const RayCaster& caster, const ContactShadowSettings& settings = {});

  /// Darkens `image` (CV_8UC3, the camera's size) where the camera's rays
  /// meet the ground under the robot: pixel * (1 - strength * hidden).
  /// robot_T_camera places the camera (frame C) in R. strength in [0, 1].
  /// Returns the pixels it may have changed (empty when none). cover
  /// (optional, CV_32FC1 of the image's size, e.g. RobotLayer::alpha): pixels
  /// it covers wholly (>= 1) are skipped, as the robot hides them anyway.
  cv::Rect apply(const CameraModel& camera, const Eigen::Isometry3d& robot_T_camera, float strength,
                 cv::Mat& image, const cv::Mat* cover = nullptr) const;

  /// The hidden share at a ground point (x, y) of R, bilinear; 0 off the grid.
  float hiddenAt(double x, double y) const;
  /// The grid's ground rectangle in R (m); empty for no shadow.
  const Eigen::AlignedBox2d& area() const { return area_; }
  /// The grid: CV_32FC1, row j at y = area.min.y + j cell, column i at x.
  const cv::Mat& grid() const { return grid_; }

 private:
  cv::Rect screenBounds(const CameraModel& camera, const Eigen::Isometry3d& camera_T_robot) const;
  // Whether any grid cell the ground quad with these corners (in cells;
  // empty at or above the horizon) reads can darken a pixel.
  bool mayDarken(const std::array<std::optional<Eigen::Vector2d>, 4>& corners) const;
  // Darkens the pixels of one block (rotation and origin: robot_T_camera's).
  void shadeBlock(const CameraModel& camera, const Eigen::Matrix3d& rotation,
                  const Eigen::Vector3d& origin, float strength, const cv::Rect& block,
                  const cv::Mat* cover, cv::Mat& image) const;

  Eigen::AlignedBox2d area_;
  double cell_ = 0.0;
  cv::Mat grid_;
  cv::Mat shaded_sum_;  // CV_32SC1 summed-area table of cells that can darken
};

}  // namespace spir
