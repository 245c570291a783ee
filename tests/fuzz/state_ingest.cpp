// State, command and frame ingest in any order, with any values: a fresh
// Engine per input takes a sequence of operations read off the bytes (a
// state, a command, a valid frame at some stamp and pose, a small frame
// rendered at some time, a view change). Properties: nothing escapes as an
// exception, every frame drawn is finite, and one far-future stamp does not
// freeze the engine: a consistent run of states later than everything held
// is taken up again.
#include "fuzz_support.h"

#include <spir/engine/engine.h>
#include <spir/engine/jpeg.h>

#include <opencv2/core.hpp>

#include <cmath>
#include <stdexcept>

namespace {

using namespace spir;

const CameraModel kCamera = CameraModel::fromVerticalFov(32, 24, 1.0);

Pose3 poseFrom(fuzz::Bytes& in) {
  const double x = in.number(), y = in.number(), yaw = in.number();
  Pose3 pose = Pose3::Identity();
  if (std::isfinite(yaw)) pose.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).matrix();
  pose.translation() = Eigen::Vector3d(x, y, 0.0);
  return pose;
}

void checkFinite(const FrameInfo& info) {
  if (!info.has_background) return;
  if (!info.world_T_robot.matrix().allFinite())
    fuzz::fail("a frame drew the robot at a non-finite pose");
  if (!info.world_T_camera.matrix().allFinite())
    fuzz::fail("a frame's background camera is not finite");
  if (!std::isfinite(info.horizon.count()) || info.horizon.count() < 0.0) {
    fuzz::fail("a prediction horizon that is negative or not finite");
  }
}

ViewSettings viewFrom(fuzz::Bytes& in) {
  const std::uint8_t pick = in.byte();
  ViewSettings view;
  view.prediction.mode = static_cast<PredictionMode>(pick % 3);
  view.ghost.enabled = (pick & 4) != 0;
  view.zoom.mode = static_cast<ZoomMode>((pick >> 3) % 3);
  view.guide_lines = (pick & 32) != 0;
  if (pick & 64) {
    view.zoom.k = in.number();
    view.zoom.s_max = in.number();
    view.zoom.s_min = in.number();
    view.distance_threshold = in.number();
    view.prediction.max_horizon = Seconds(in.number());
  }
  if (pick & 128) {
    view.shading.light_R = Eigen::Vector3d(in.number(), in.number(), in.number());
    view.shading.ambient = static_cast<float>(in.number());
    view.path_style.pattern = static_cast<LinePattern>(in.byte() % 3);
    view.path_style.dash_m = static_cast<float>(in.number());
    view.path_style.gap_m = static_cast<float>(in.number());
    view.axle_style.width_px = static_cast<float>(in.number());
    view.ghost.opacity = static_cast<float>(in.number());
  }
  return view;
}

// After the input: states 100 s after the newest held, 0.02 s apart, as a
// robot whose clock jumped forward sends them; the history must take them.
void checkRecovers(Engine& engine) {
  const std::optional<RobotState> newest = engine.poses().newest();
  const double base = newest ? toSeconds(newest->stamp) + 100.0 : 0.0;
  if (!std::isfinite(base) || std::abs(base) > 1e9) return;  // no run can be told apart there
  RobotState state;
  for (int i = 0; i < 40; ++i) {
    state.stamp = robotTime(base + 0.02 * i);
    engine.pushState(state);
  }
  const std::optional<RobotState> after = engine.poses().newest();
  if (!after || after->stamp != state.stamp)
    fuzz::fail("a consistent later run of states was not taken");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Bytes in(data, size);
  EngineSettings settings;
  settings.store.max_records = 16;
  settings.view.prediction.mode = PredictionMode::kCommands;
  Engine engine(settings, defaultRobotModel());
  const Pose3 robot_T_camera = settings.robot.robot_T_camera;
  cv::Mat out;
  for (int op = 0; op < 64 && !in.empty(); ++op) {
    const std::uint8_t kind = in.byte();
    switch (kind % 5) {
      case 0: {
        RobotState state;
        state.stamp = robotTime(in.number());
        state.world_T_robot = poseFrom(in);
        state.speed = in.number();
        state.steering = in.number();
        state.yaw_rate = in.number();
        engine.pushState(state);
        break;
      }
      case 1:
        engine.pushCommand({stationTime(in.number()), in.number(), in.number()});
        break;
      case 2: {
        const double stamp = in.number();
        std::optional<Pose3> pose;
        if (kind & 8) pose = poseFrom(in);
        engine.pushImage({robotTime(stamp), fuzz::smallJpeg(), kCamera, robot_T_camera, pose});
        break;
      }
      case 3: {
        const int width = 16 + in.byte() % 48;
        const int height = 16 + in.byte() % 32;
        if (out.cols != width || out.rows != height) out.create(height, width, CV_8UC3);
        checkFinite(engine.renderFrame(stationTime(in.number()), out));
        break;
      }
      case 4:
        try {
          engine.setView(viewFrom(in));
        } catch (const std::invalid_argument&) {
          // documented: an inconsistent view is refused, the old one kept
        }
        break;
    }
  }
  checkRecovers(engine);
  return 0;
}
