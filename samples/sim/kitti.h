#pragma once
// KITTI odometry sequences into the log format (docs/log-format.md).
//
// A sequence folder holds image_l/ or image_0/ (PNG frames), poses.txt (per
// frame the 3x4 pose of camera 0 in the world of camera 0 at frame 0, y down,
// z forward), calib.txt (P0 ... as 12 numbers a line, with or without a "P0:"
// label) and optionally times.txt (seconds; else 10 Hz).
//
// Frames: the log's world W is z up with its origin at the car's frame R at
// the first frame, so world_T_camera_i = robot_T_camera * kitti_T_camera_i
// and world_T_robot_i = world_T_camera_i * robot_T_camera^-1.

#include <spir/log/log.h>

#include <cstdint>
#include <filesystem>
#include <vector>

namespace spir::samples {

/// The car KITTI drove (a VW Passat estate, about 4.8 m x 1.8 m x 1.5 m,
/// wheelbase 2.7 m), R at the rear axle, with camera 0 on the roof at the
/// given body-frame position (default: 1.3 m ahead of the rear axle, centred,
/// 1.65 m above the road, looking level ahead).
RobotDescription kittiCar(const Eigen::Vector3d& camera_xyz = {1.3, 0.0, 1.65});

/// The readers take regular files of at most this many bytes (KITTI's
/// longest poses.txt is under 1 MiB).
inline constexpr std::uintmax_t kMaxKittiTextBytes = 64ull << 20;
/// A frame's file is read whole up to 64 MiB, and decoded only when its
/// header declares at most 8192 on a side and 7680 x 4320 pixels (KITTI's
/// are 1241 x 376).
inline constexpr std::uintmax_t kMaxKittiImageBytes = 64ull << 20;
inline constexpr std::int64_t kMaxKittiPixels = 7680ll * 4320;

/// poses.txt: one 3x4 row-major matrix per line, re-orthonormalised (the
/// files carry 7 digits). Throws LogError naming the file and line.
std::vector<Pose3> readKittiPoses(const std::filesystem::path& path);
/// calib.txt: camera 0's intrinsics from its P0 line, at the image size given.
CameraModel readKittiCalib(const std::filesystem::path& path, int width, int height);

struct KittiImport {
  std::size_t frames = 0;
  double length = 0.0;    ///< m driven
  double duration = 0.0;  ///< s
};

/// Writes the log. `car` gives the body, kinematics and camera mount (its
/// camera intrinsics are replaced by calib.txt's). Images are re-encoded as
/// JPEG at `jpeg_quality`. Throws LogError for a broken sequence, and
/// std::invalid_argument (claimOutput) before reading anything when `out`
/// exists and is not an empty folder, unless `force` and it is a spir log.
KittiImport importKitti(const std::filesystem::path& sequence, const std::filesystem::path& out,
                        const RobotDescription& car, int jpeg_quality = 90, bool force = false);

}  // namespace spir::samples
