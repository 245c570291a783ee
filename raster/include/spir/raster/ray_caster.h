#pragma once
// Ray casting a robot model with Embree 3 (docs/spec.md §4).
//
// The BVHs are built once, in the robot frame R, when the caster is made: one
// per mesh, instanced once per part. Per frame only the part transforms (the
// steered wheels) change, which re-commits the small top-level scene, and
// the rays are transformed into R: the mesh is never touched.
//
// Rays are cast only inside the screen bounds of the model, in 4x4 packets,
// tiles in parallel (TBB; the library never sets the thread count). With
// anti-aliasing on, each pixel first gets one ray at its centre; pixels whose
// surface key (part, material, or none) differs from a 4-neighbour's are then
// re-cast: 16 samples, stratified and N-rooks, where the silhouette is (a
// miss at the pixel or a neighbour: coverage changes), and 4 on a rotated
// grid at an edge between two robot surfaces (coverage stays 1; only the
// colour blends).
//
// Embree is hidden: no Embree type appears here. Embree errors surface as
// RasterError.
//
// Thread safety: render() may run on several threads at once on one caster
// (each with its own RobotLayer); setPartTransforms() must not overlap any
// render().

#include "spir/raster/camera.h"
#include "spir/raster/robot_model.h"

#include <Eigen/Geometry>
#include <opencv2/core/mat.hpp>

#include <cstddef>
#include <memory>
#include <stdexcept>
#include <vector>

namespace spir {

class RasterError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ShadingSettings {
  Eigen::Vector3d light_R =
      Eigen::Vector3d(0.4, 0.5, 1.0).normalized();  ///< towards the light, in R
  float ambient = 0.35f;  ///< share of light that ignores orientation, [0, 1]
  bool antialias = true;
  /// Test reference: 16 samples in every pixel (slow; what AA approximates).
  bool supersample_everything = false;
  /// Test reference: undistort every ray by Newton iteration instead of
  /// interpolating an exactly undistorted 8-pixel grid (slow).
  bool exact_distortion = false;
};

/// Throws std::invalid_argument unless light_R is finite and not zero,
/// ambient lies in [0, 1]. (A translucent ghost is the compositor's
/// mergeGhost with a GhostLook, not a shading setting.)
void validate(const ShadingSettings& shading);

/// What render() writes, at the camera's size. Owned by the caller and reused
/// frame after frame: render() allocates only when the size changes.
struct RobotLayer {
  cv::Mat colour;   ///< CV_8UC3 BGR (sRGB), valid where alpha > 0
  cv::Mat alpha;    ///< CV_32FC1 coverage, [0, 1]
  cv::Mat depth;    ///< CV_32FC1 camera depth z (m) of the nearest hit, +inf where none
  cv::Mat id;       ///< CV_32SC1 part index + 1 at the pixel centre, 0 where none
  cv::Mat key;      ///< CV_32SC1 scratch: surface key (part, material) for edge detection
  cv::Mat rays;     ///< CV_32FC2 scratch: undistortion grid for distorted cameras
  cv::Rect bounds;  ///< the pixels render() wrote; everything outside is empty
};

struct RenderStats {
  std::size_t primary_rays = 0;
  std::size_t refined_pixels = 0;   ///< pixels re-cast (silhouette + interior)
  std::size_t interior_pixels = 0;  ///< of those, edges between robot surfaces (4 samples)
  std::size_t extra_rays = 0;
  cv::Rect bounds;
};

/// m: the farthest a camera may be from the model it renders.
inline constexpr double kMaxCameraDistance = 1e6;

class RayCaster {
 public:
  /// Builds the BVHs. Throws RasterError (Embree failure) or MeshError
  /// (invalid mesh).
  explicit RayCaster(RobotModel model);
  ~RayCaster();
  RayCaster(RayCaster&&) noexcept;
  RayCaster& operator=(RayCaster&&) noexcept;

  const RobotModel& model() const;

  /// robot_T_part for every part, in part order (see steeredPartTransforms).
  void setPartTransforms(const std::vector<Eigen::Isometry3d>& robot_T_parts);

  /// Renders the model as seen by `camera`, placed in R by robot_T_camera
  /// (camera frame C to R). Clears what the previous frame wrote in `out`.
  /// A camera farther than kMaxCameraDistance from the model sees nothing
  /// (the layer is left empty). Throws RasterError for a non-finite pose
  /// (rays Embree cannot take) and for an error Embree reported while
  /// rendering (the layer is then incomplete).
  /// Throws std::invalid_argument for shading that fails validate().
  RenderStats render(const CameraModel& camera, const Eigen::Isometry3d& robot_T_camera,
                     const ShadingSettings& shading, RobotLayer& out) const;

  /// For each point (in R, metres), the share of a sky-like light the model
  /// hides from it: `rays` directions over the upper hemisphere (about R's
  /// +z), cosine-weighted and stratified, the same for every point, each
  /// tested with an Embree occlusion ray against the parts as last set.
  /// Returns values in [0, 1] in the points' order; points in parallel
  /// (TBB). Same thread rules as render(). rays >= 1.
  std::vector<float> skyOcclusion(const std::vector<Eigen::Vector3d>& points_R, int rays) const;

 private:
  friend struct RayCasterTesting;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// For spir's own tests only: makes the caster's Embree device report an
/// error, as a failure inside Embree would.
struct RayCasterTesting {
  static void provokeDeviceError(const RayCaster& caster);
};

}  // namespace spir
