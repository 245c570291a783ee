// spir_narrowband: the paper's experiment without pixels.
//
// A robot laps the driving-school course at 1 m/s. Its poses (50 Hz) and
// camera frames (10 Hz) cross the paper's narrow link (an image every 1.4 s,
// 1.9 s late; poses 0.5 s late). At 30 display frames per second the operator
// side picks a background, zooms and computes the guide lines, exactly as the
// renderer will, and measures what the operator would see: how tall the CG
// robot is on screen, how much it jumps when the background switches, how old
// the background is. It compares the paper's conditions:
//
//   existing-spir  distance-threshold backgrounds, no zoom, no lines (B)
//   paper-spir     the same backgrounds with zoom and guide lines     (C)
//   in-view        spir's in-view selection, robot-centred zoom, lines
//
//   spir_narrowband [seconds=253] [--threshold D=8] [--check] [--stills DIR]
//
// D is the distance threshold (m) of the existing and paper conditions. With
// --check it exits 1 unless the on-screen height's CV drops below 0.6 of
// existing SPIR's with the paper's zoom and below 0.25 of it with in-view
// selection (measured over one lap: 0.51, 0.25 and 0.045).
//
// With --stills the camera frames are rendered from the driving-school world
// (by the same ray caster that draws the robot), and at a quarter, half and
// three quarters of the drive each condition's SPIR view is rendered by a
// spir::Engine and written to DIR, with the three side by side.

#include "course.h"
#include "world.h"

#include <spir/engine/engine.h>

#include <spir/engine/guide_lines.h>
#include <spir/engine/link_model.h>
#include <spir/engine/selection.h>
#include <spir/engine/zoom.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <string>

namespace {

struct Condition {
  const char* name;
  spir::ZoomMode zoom;
  bool lines;
  bool in_view;
};

struct Result {
  int frames = 0;
  int switches = 0;
  int fallbacks = 0;
  int off_screen = 0;    // frames with the robot outside the view
  double age_sum = 0.0;  // background age, s
  double height_sum = 0.0;
  double height_sq = 0.0;
  int heights = 0;
  double jump_sum = 0.0;  // |height change| / height at switches
  int jumps = 0;
  double lag_sum = 0.0;  // drawn pose vs true pose, m
  std::size_t line_points = 0;

  double cv() const {
    const double mean = height_sum / heights;
    return std::sqrt(std::max(0.0, height_sq / heights - mean * mean)) / mean;
  }
};

// The robot's on-screen height: the vertical extent of its projected body box.
std::optional<double> screenHeight(const spir::CameraModel& camera,
                                   const spir::Pose3& camera_T_robot,
                                   const Eigen::AlignedBox3d& body) {
  double top = 1e300;
  double bottom = -1e300;
  for (int i = 0; i < 8; ++i) {
    const auto p = camera.project(camera_T_robot *
                                  body.corner(static_cast<Eigen::AlignedBox3d::CornerType>(i)));
    if (!p || !camera.contains(*p)) return std::nullopt;
    top = std::min(top, p->y());
    bottom = std::max(bottom, p->y());
  }
  return bottom - top;
}

}  // namespace

int main(int argc, char** argv) {
  double duration = 253.0;  // one lap at 1 m/s
  double threshold = 8.0;
  bool check = false;
  std::filesystem::path stills;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--check") == 0) {
      check = true;
    } else if (std::strcmp(argv[i], "--stills") == 0 && i + 1 < argc) {
      stills = argv[++i];
    } else if (std::strcmp(argv[i], "--threshold") == 0 && i + 1 < argc &&
               std::atof(argv[i + 1]) > 0.0) {
      threshold = std::atof(argv[++i]);
    } else if (std::atof(argv[i]) > 0.0) {
      duration = std::atof(argv[i]);
    } else {
      std::fprintf(stderr,
                   "usage: spir_narrowband [seconds > 0] [--threshold D > 0] [--check] "
                   "[--stills DIR]\n");
      return 2;
    }
  }

  // Step 1: the drive, with ground truth.
  const spir::samples::Course course = spir::samples::Course::drivingSchool();
  const spir::RobotDescription robot = spir::defaultRobotDescription();
  spir::samples::Driver driver(course, robot.kinematics, 1.0, 4.0);
  std::vector<spir::RobotState> truth;
  spir::RobotState state;
  state.stamp = spir::robotTime(0.0);
  state.world_T_robot = course.poseAt(0.0);
  state.speed = 1.0;
  for (double t = 0.0; t <= duration + 1e-9; t += 0.02) {
    truth.push_back(state);
    state = driver.step(state, 0.02);
  }
  double position_error = 0.0;
  double arc = 0.0;
  for (const auto& s : truth) {
    const Eigen::Vector2d p = s.world_T_robot.translation().head<2>();
    position_error += course.distanceTo(p, arc);
    arc = course.nearestArcLength(p, arc);
  }
  std::printf("drive: %.0f s, %zu pose samples, mean distance to the centre line %.3f m\n",
              duration, truth.size(), position_error / truth.size());
  std::printf(
      "link: paper-spir (image every 1.4 s, 1.9 s late; poses 0.5 s late); "
      "distance threshold %.1f m\n",
      threshold);

  std::vector<spir::RobotTime> pose_stamps;
  std::vector<spir::RobotTime> image_stamps;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    pose_stamps.push_back(truth[i].stamp);
    if (i % 5 == 0) image_stamps.push_back(truth[i].stamp);  // 10 Hz camera
  }
  // The camera frame as the link sends it (content does not matter here).
  const spir::CameraModel camera = spir::CameraModel::fromVerticalFov(640, 480, M_PI / 3);
  cv::Mat frame(480, 640, CV_8UC3, cv::Scalar(120, 130, 110));
  cv::rectangle(frame, {0, 240}, {640, 480}, cv::Scalar(60, 60, 60), cv::FILLED);

  // With stills, camera frames show the world, rendered once per sent image.
  std::unique_ptr<spir::RayCaster> world;
  std::map<std::size_t, std::vector<std::uint8_t>> rendered;
  spir::RobotLayer world_scratch;
  cv::Mat world_frame;
  const std::vector<double> still_times{duration / 4, duration / 2, 3 * duration / 4};
  std::map<double, std::vector<cv::Mat>> still_frames;
  if (!stills.empty()) {
    std::filesystem::create_directories(stills);
    world = std::make_unique<spir::RayCaster>(spir::samples::drivingSchoolWorld(course));
  }

  const Condition conditions[] = {{"existing-spir", spir::ZoomMode::kOff, false, false},
                                  {"paper-spir", spir::ZoomMode::kPaper, true, false},
                                  {"in-view", spir::ZoomMode::kRobotCentred, true, true}};
  std::printf("\n%-14s %6s %8s %9s %8s %9s %10s %7s %14s %7s\n", "condition", "frames", "switches",
              "fallback", "off-view", "bg age s", "height px", "CV", "jump (seen)", "lag m");
  std::vector<Result> results;
  for (const Condition& condition : conditions) {
    // Step 2: the link, seeded, and the operator side's engine state.
    spir::LinkModel link(spir::linkPreset("paper-spir"), 7);
    const std::vector<std::uint8_t> flat_jpeg = link.encodeImage(frame);
    const auto jpegOf = [&](std::size_t image) -> const std::vector<std::uint8_t>& {
      if (!world) return flat_jpeg;
      auto it = rendered.find(image);
      if (it == rendered.end()) {
        const spir::RobotState& at = truth[image * 5];
        spir::samples::renderWorld(*world, camera, at.world_T_robot * robot.robot_T_camera,
                                   world_scratch, world_frame);
        it = rendered.emplace(image, link.encodeImage(world_frame)).first;
      }
      return it->second;
    };
    const std::vector<std::uint8_t>& jpeg = flat_jpeg;
    const std::vector<spir::Arrival> arrivals =
        spir::simulateLink(link, pose_stamps, image_stamps,
                           std::vector<std::size_t>(image_stamps.size(), jpeg.size()));
    spir::PoseHistory history;
    spir::RecordStore store;
    std::unique_ptr<spir::SelectionPolicy> policy;
    if (condition.in_view) {
      policy = std::make_unique<spir::InViewPolicy>(robot.body);
    } else {
      policy = std::make_unique<spir::DistanceThresholdPolicy>(threshold, robot.body);
    }
    spir::ZoomSettings zoom_settings;
    zoom_settings.mode = condition.zoom;
    // The same condition as an embeddable engine, for the stills.
    std::unique_ptr<spir::Engine> engine;
    if (world) {
      spir::EngineSettings es;
      es.robot = robot;
      es.view.selection = condition.in_view ? spir::SelectionRule::kInView
                                       : spir::SelectionRule::kDistanceThreshold;
      es.view.distance_threshold = threshold;
      es.view.zoom = zoom_settings;
      es.view.guide_lines = condition.lines;
      es.view.link_label = std::string(condition.name) + "   link paper-spir";
      engine = std::make_unique<spir::Engine>(es, spir::defaultRobotModel());
    }
    std::size_t next_still = 0;

    // Step 3: display frames at 30 Hz on the station clock.
    Result r;
    std::size_t next = 0;
    std::optional<spir::RecordId> current;
    double last_height = 0.0;
    for (int f = 0; f * (1.0 / 30.0) <= duration; ++f) {
      const spir::StationTime now = spir::stationTime(f / 30.0);
      for (; next < arrivals.size() && arrivals[next].at <= now; ++next) {
        const spir::Arrival& a = arrivals[next];
        if (a.stream == spir::Stream::kPoses) {
          history.insert(truth[a.index]);
          if (engine) engine->pushState(truth[a.index]);
        } else {
          store.insert({image_stamps[a.index], jpeg, camera, robot.robot_T_camera, std::nullopt},
                       &history);
          if (engine) {
            engine->pushImage({image_stamps[a.index], jpegOf(a.index), camera,
                               robot.robot_T_camera, std::nullopt});
          }
        }
      }
      if (engine && next_still < still_times.size() && f / 30.0 >= still_times[next_still]) {
        cv::Mat view(480, 640, CV_8UC3);
        engine->renderFrame(now, view);
        char name[96];
        std::snprintf(name, sizeof name, "%s_t%03d.png", condition.name,
                      static_cast<int>(still_times[next_still]));
        if (!cv::imwrite((stills / name).string(), view)) {
          std::fprintf(stderr, "cannot write %s\n", (stills / name).string().c_str());
          return 1;
        }
        still_frames[still_times[next_still]].push_back(view);
        ++next_still;
      }
      const auto latest = history.newest();
      if (!latest) continue;
      const spir::Selection selection =
          policy->select({store, latest->world_T_robot, latest->stamp, current});
      if (!selection.record) continue;
      const spir::PastImageRecord& record = *selection.record;
      const bool switched = current && *current != record.id;
      current = record.id;
      store.setOnScreen(record.id);

      const spir::Pose3 camera_T_robot = record.world_T_camera().inverse() * latest->world_T_robot;
      const spir::Zoom zoom = spir::computeZoom(record.camera, camera_T_robot, robot.body,
                                                robot.height(), zoom_settings, 640, 480);
      if (condition.lines) {
        for (const auto& line : spir::computeGuideLines(robot.kinematics, *latest, {}).lines) {
          r.line_points += line.points_R.size();
        }
      }
      ++r.frames;
      r.fallbacks += selection.fallback();
      r.switches += switched;
      r.age_sum += (latest->stamp - record.stamp).count();
      const std::size_t truth_index = std::min<std::size_t>(truth.size() - 1, f * 50 / 30);
      r.lag_sum +=
          (truth[truth_index].world_T_robot.translation() - latest->world_T_robot.translation())
              .norm();
      const auto height = screenHeight(zoom.output, camera_T_robot, robot.body);
      if (!height) {
        ++r.off_screen;
        last_height = 0.0;
        continue;
      }
      if (switched && last_height > 0.0) {
        r.jump_sum += std::abs(*height - last_height) / last_height;
        ++r.jumps;
      }
      last_height = *height;
      r.height_sum += *height;
      r.height_sq += *height * *height;
      ++r.heights;
    }
    std::printf("%-14s %6d %8d %9d %8d %9.2f %10.1f %7.3f %7.1f%% (%3d) %7.3f\n", condition.name,
                r.frames, r.switches, r.fallbacks, r.off_screen, r.age_sum / r.frames,
                r.height_sum / r.heights, r.cv(), 100.0 * r.jump_sum / std::max(1, r.jumps),
                r.jumps, r.lag_sum / r.frames);
    results.push_back(r);
  }
  std::printf(
      "\nheight px: the CG robot's on-screen height (640x480 view); CV: its coefficient of\n"
      "variation; jump: mean height change at the switches where the robot was seen both\n"
      "before and after (how many); off-view: frames with part of the robot outside the\n"
      "view (the paper's centred crop loses a robot that is off the image centre); lag m:\n"
      "drawn pose vs true pose (the 0.5 s pose delay the guide lines help with).\n"
      "Guide-line points per frame: %zu (paper-spir).\n",
      results[1].line_points / std::max(1, results[1].frames));
  for (const auto& [t, views] : still_frames) {
    cv::Mat row;
    cv::hconcat(views, row);
    char name[64];
    std::snprintf(name, sizeof name, "side_by_side_t%03d.png", static_cast<int>(t));
    if (!cv::imwrite((stills / name).string(), row)) {
      std::fprintf(stderr, "cannot write %s\n", (stills / name).string().c_str());
      return 1;
    }
  }
  if (!stills.empty()) {
    std::printf("\nstills: %zu camera frames rendered from the world; SPIR views in %s\n"
                "(side_by_side_*.png: existing-spir | paper-spir | in-view)\n",
                rendered.size(), stills.string().c_str());
  }
  if (check &&
      !(results[1].cv() < 0.6 * results[0].cv() && results[2].cv() < 0.25 * results[0].cv())) {
    std::fprintf(stderr, "check failed: zoom did not steady the robot's on-screen height\n");
    return 1;
  }
  return 0;
}
