// Ground truth for the whole chain: a simulated drive, written as a log,
// replayed through the link and the engine, checked against what the
// simulator knows (where the robot really was, and what a camera there sees).

#include "replay/replay.h"
#include "sim/course.h"
#include "sim/simulator.h"

#include "test_support.h"

#include <spir/engine/config.h>
#include <spir/engine/robot_file.h>
#include <spir/log/link_scenario.h>
#include <spir/raster/compositor.h>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include <unistd.h>

#include <fstream>
#include <map>
#include <random>
#include <sstream>

namespace spir::samples {
namespace {

namespace fs = std::filesystem;

// One simulated drive shared by the tests: 40 s from the start of the lap.
// The log is written once (Replay.WritesTheSharedLog, CTest's fixture) to
// SPIR_SAMPLE_TEST_LOG; each test re-drives the simulator for the truth
// (cheap: no rendering), and writes the log itself if it is not there.
class Replay : public testing::Test {
 protected:
  static SimSettings simSettings() {
    SimSettings settings;
    settings.duration = 40.0;
    settings.seed = 1;
    return settings;
  }
  static void SetUpTestSuite() {
    sim_ = new Simulator(simSettings());
    log_dir_ = SPIR_SAMPLE_TEST_LOG;
    if (!upToDate()) writeSharedLog();
  }
  static void TearDownTestSuite() {
    delete sim_;
    sim_ = nullptr;
  }
  // A log an older simulator wrote (another format version) is written anew.
  static std::string doneText() {
    return "complete, log format version " + std::to_string(kLogFormatVersion) + "\n";
  }
  static bool upToDate() {
    std::ifstream in(log_dir_ / "done");
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    return text == doneText();
  }
  // Written to a private folder first and renamed: concurrent writers (tests
  // run by hand in parallel) cannot leave a half log behind.
  static void writeSharedLog() {
    const fs::path tmp = log_dir_.string() + ".tmp" + std::to_string(getpid());
    fs::remove_all(tmp);
    sim_->writeLog(tmp);
    std::ofstream(tmp / "done") << doneText();
    std::error_code error;
    if (fs::exists(log_dir_) && !upToDate()) fs::remove_all(log_dir_);
    fs::rename(tmp, log_dir_, error);
    if (error) fs::remove_all(tmp);  // another process got there first
    ASSERT_TRUE(fs::exists(log_dir_ / "done"));
  }

  // Condition `c` over its paper link, or over `link` (a preset or scenario
  // file); `tag` keeps the scratch folder apart from other tests'.
  static ReplayOptions options(Condition c, const std::string& link = "",
                               const std::string& tag = "") {
    ReplayOptions o;
    o.log = log_dir_;
    o.out = test::scratchPath("spir_replay_test_" + std::string(conditionName(c)) + link + tag);
    fs::remove_all(o.out);
    o.condition = c;
    if (!link.empty()) o.link = linkNamed(link);
    o.width = 640;
    o.height = 480;
    o.fps = 10.0;
    return o;
  }

  static Simulator* sim_;
  static fs::path log_dir_;
};
Simulator* Replay::sim_ = nullptr;
fs::path Replay::log_dir_;

// frames.csv as rows of named fields, through the library's reader, and
// with the header this version writes.
std::vector<FramesCsvRecord> readFrames(const fs::path& file) {
  std::ifstream in(file);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, framesCsvHeader());
  return readFramesCsv(file);
}

TEST_F(Replay, WritesTheSharedLog) {
  const Log log = readLog(log_dir_);
  EXPECT_NE(log.source.find("seed 1, 40.0 s"), std::string::npos) << log.source;
  EXPECT_EQ(log.images.size(), 401u);
  EXPECT_EQ(log.poses.size(), 2001u);
  // The logged poses are the simulator's truth.
  EXPECT_TRUE(log.poses[1234].world_T_robot.isApprox(sim_->truth()[1234].world_T_robot, 1e-9));
}

// Over the frames with a background: how far the drawn robot's origin lies
// from an independent projection of the truth (where the background camera
// really was, where the robot really is), by OpenCV (cv::projectPoints, or
// cv::fisheye for an equidistant lens with zero coefficients) with the crop
// as a change of pixel coordinates. Returns the frames checked and the worst
// error (px).
std::pair<int, double> originErrors(const std::vector<FramesCsvRecord>& rows, const Simulator& sim,
                                    const Pose3& robot_T_camera, const CameraModel& camera,
                                    const ReplayOptions& o, bool fisheye) {
  int checked = 0;
  double worst = 0.0;
  for (const auto& r : rows) {
    if (r.at("record_id").empty() || r.at("origin_u").empty()) continue;
    const RobotState at_capture = sim.truthAt(robotTime(std::stod(r.at("record_stamp"))));
    const RobotState now = sim.truthAt(robotTime(std::stod(r.at("pose_stamp"))));
    const Pose3 camera_T_robot =
        (at_capture.world_T_robot * robot_T_camera).inverse() * now.world_T_robot;
    const double cx = std::stod(r.at("crop_x")), cy = std::stod(r.at("crop_y"));
    const double sx = o.width / std::stod(r.at("crop_w")),
                 sy = o.height / std::stod(r.at("crop_h"));
    const cv::Matx33d K(camera.fx() * sx, 0, (camera.cx() - cx) * sx - 0.5, 0, camera.fy() * sy,
                        (camera.cy() - cy) * sy - 0.5, 0, 0, 1);
    const Eigen::Vector3d t = camera_T_robot.translation();
    const std::vector<cv::Point3d> origin{{t.x(), t.y(), t.z()}};
    std::vector<cv::Point2d> projected;
    if (fisheye) {
      cv::fisheye::projectPoints(origin, projected, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K,
                                 cv::Vec4d(0, 0, 0, 0));
    } else {
      cv::projectPoints(origin, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, cv::noArray(),
                        projected);
    }
    worst = std::max(worst, std::hypot(projected[0].x - std::stod(r.at("origin_u")),
                                       projected[0].y - std::stod(r.at("origin_v"))));
    ++checked;
  }
  return {checked, worst};
}

TEST_F(Replay, OriginMatchesAnIndependentProjectionOfTheTruth) {
  const ReplayOptions o = options(Condition::kSpir, "ideal");
  runReplay(o);
  const std::vector<FramesCsvRecord> rows = readFrames(o.out / "frames.csv");
  ASSERT_EQ(rows.size(), 401u);
  const Pose3 robot_T_camera = sim_->robot().robot_T_camera;
  const CameraModel& camera = sim_->camera();
  const auto [checked, worst] = originErrors(rows, *sim_, robot_T_camera, camera, o, false);
  EXPECT_GT(checked, 300);
  EXPECT_LT(worst, 0.5) << "px, worst over " << checked << " frames";
  std::printf("origin vs the true robot's projection: worst %.4f px over %d frames\n", worst,
              checked);
}

TEST_F(Replay, RobotMaskOverlapsTheTrueThirdPersonView) {
  ReplayOptions o = options(Condition::kSpir, "ideal");
  o.fps = 2.0;
  int compared = 0;
  double worst = 1.0;
  cv::Mat truth_image, truth_mask;
  const Pose3 robot_T_camera = sim_->robot().robot_T_camera;
  runReplay(o, [&](const ReplayFrame& f) {
    if (!f.info || !f.info->has_background || f.info->robot_pixels < 400) return;
    // The simulator's view of the real robot from the same past camera.
    const Pose3 world_T_camera = sim_->truthAt(f.info->record_stamp).world_T_robot * robot_T_camera;
    sim_->renderThirdPerson(f.info->zoom->output, world_T_camera, sim_->truthAt(f.info->pose_stamp),
                            truth_image, &truth_mask);
    const cv::Mat drawn = f.engine->robotLayer().alpha > 0.5f;
    const double inter = cv::countNonZero(drawn & truth_mask);
    const double uni = cv::countNonZero(drawn | truth_mask);
    worst = std::min(worst, inter / uni);
    ++compared;
  });
  EXPECT_GT(compared, 40);
  EXPECT_GE(worst, 0.95) << "IoU, worst over " << compared << " frames";
  std::printf("robot mask IoU against the true third-person render: worst %.4f over %d frames\n",
              worst, compared);
}

// The contact shadow against the simulator's truth, over an ideal link
// (the drawn robot is the true one): frames with the shadow and without
// differ only where the true camera's ray meets the ground within the
// shadow's reach of the true robot's footprint, and the ground right beside
// the footprint, where the robot hides most of the sky, is darker.
TEST_F(Replay, ShadowDarkensOnlyTheGroundUnderTheTrueRobot) {
  ReplayOptions lit = options(Condition::kSpir, "ideal", "_shadow");
  lit.fps = 2.0;
  ReplayOptions plain = lit;
  plain.out += "_plain";
  plain.shadow = 0.0f;
  std::map<int, cv::Mat> plain_frames;
  runReplay(plain, [&](const ReplayFrame& f) {
    if (f.info && f.info->has_background) plain_frames[f.frame] = f.image->clone();
  });
  const Pose3 robot_T_camera = sim_->robot().robot_T_camera;
  const Eigen::AlignedBox3d bounds = robotModelFor(sim_->robot()).bounds();
  const Eigen::AlignedBox2d footprint(bounds.min().head<2>(), bounds.max().head<2>());
  const double reach =
      std::max(0.2, 0.5 * (bounds.max().z() - bounds.min().z()));  // ContactShadowSettings' default
  int frames = 0;
  long changed = 0;
  long beside = 0;
  double beside_ratio = 0.0;
  cv::Mat truth_image, truth_mask;
  runReplay(lit, [&](const ReplayFrame& f) {
    if (!f.info || !f.info->has_background || f.info->robot_pixels < 400) return;
    const cv::Mat& before = plain_frames.at(f.frame);
    const CameraModel& camera = f.info->zoom->output;
    const Pose3 world_T_camera = sim_->truthAt(f.info->record_stamp).world_T_robot * robot_T_camera;
    const Pose3 robot_T_world = sim_->truthAt(f.info->pose_stamp).world_T_robot.inverse();
    sim_->renderThirdPerson(camera, world_T_camera, sim_->truthAt(f.info->pose_stamp), truth_image,
                            &truth_mask);
    cv::dilate(truth_mask, truth_mask, cv::Mat(), cv::Point(-1, -1), 2);
    ++frames;
    for (int y = 0; y < before.rows; ++y) {
      for (int x = 0; x < before.cols; ++x) {
        // Where the true camera's ray through the pixel meets the ground, in the true R.
        const Eigen::Vector3d ray_W = world_T_camera.linear() * camera.unproject({x, y});
        const Eigen::Vector3d eye = world_T_camera.translation();
        const bool ground = ray_W.z() < 0.0;
        const Eigen::Vector3d at_R = robot_T_world * (eye - eye.z() / ray_W.z() * ray_W);
        const Eigen::Vector2d g = at_R.head<2>();
        const double outside = (g - g.cwiseMax(footprint.min()).cwiseMin(footprint.max())).norm();
        const cv::Vec3b a = before.at<cv::Vec3b>(y, x);
        const cv::Vec3b b = f.image->at<cv::Vec3b>(y, x);
        if (a != b) {
          ++changed;
          EXPECT_TRUE(ground && outside < reach + 0.01)
              << "frame " << f.frame << " pixel " << x << "," << y << ": " << outside << " m out";
        }
        if (ground && outside > 0.0 && outside < 0.05 && !truth_mask.at<std::uint8_t>(y, x) &&
            a[0] + a[1] + a[2] > 60) {
          ++beside;
          beside_ratio += static_cast<double>(b[0] + b[1] + b[2]) / (a[0] + a[1] + a[2]);
        }
      }
    }
  });
  EXPECT_GT(frames, 30);
  EXPECT_GT(changed, 1000);
  ASSERT_GT(beside, 100);
  beside_ratio /= static_cast<double>(beside);
  std::printf(
      "shadow: %ld pixels changed over %d frames; ground within 5 cm of the footprint "
      "keeps %.2f of its brightness (%ld pixels)\n",
      changed, frames, beside_ratio, beside);
  EXPECT_LT(beside_ratio, 0.8);
}

TEST_F(Replay, ZoomSteadiesTheRobotAgainstExistingSpir) {
  ReplayOptions o = options(Condition::kSpir, "", "side_by_side");
  o.side_by_side = true;
  const nlohmann::json summary = runReplay(o);
  const double existing = summary["conditions"]["B"]["robot_height"]["cv"];
  const double spir = summary["conditions"]["C"]["robot_height"]["cv"];
  std::printf("on-screen height CV: B %.3f, C %.3f\n", existing, spir);
  EXPECT_GT(summary["conditions"]["C"]["robot_height"]["frames"].get<int>(), 250);
  EXPECT_LT(spir, 0.5 * existing);
  // Every condition wrote its own CSV; A shows images but no robot.
  for (const char* name : {"A", "B", "C", "D"}) {
    EXPECT_TRUE(fs::is_regular_file(o.out / name / "frames.csv")) << name;
    EXPECT_TRUE(fs::is_regular_file(o.out / name / "summary.json")) << name;
  }
  const auto front = readFrames(o.out / "A" / "frames.csv");
  ASSERT_FALSE(front.empty());
  EXPECT_FALSE(front.back().at("record_id").empty());
  EXPECT_EQ(front.back().at("robot_px"), "0");
  EXPECT_EQ(summary["conditions"]["D"]["prediction"], "commands");
  EXPECT_GT(summary["conditions"]["A"]["records"]["received"].get<int>(),
            summary["conditions"]["C"]["records"]["received"].get<int>());
}

// The paper's literal rule (distance-threshold backgrounds, the paper's
// zoom) against existing SPIR over the same link: the zoom alone steadies
// the robot's drawn height and shrinks its jump at a background switch.
// Measured on the rendered bounding box: CV 0.287 against 0.429 on this 40 s
// drive, 0.288 against 0.428 over a whole lap (jumps 1.26 against 2.99).
TEST_F(Replay, PapersZoomSteadiesTheHeightWithThePapersSelection) {
  ReplayOptions existing = options(Condition::kExistingSpir);
  ReplayOptions literal = options(Condition::kSpir);
  literal.out += "_literal";
  fs::remove_all(literal.out);
  literal.selection = SelectionRule::kDistanceThreshold;
  literal.zoom = ZoomMode::kPaper;
  const nlohmann::json b = runReplay(existing)["robot_height"];
  const nlohmann::json c = runReplay(literal)["robot_height"];
  std::printf(
      "height CV: B %.3f, C (distance, paper zoom) %.3f; mean jump at "
      "a switch %.3f and %.3f\n",
      b["cv"].get<double>(), c["cv"].get<double>(), b["switch_jump_mean"].get<double>(),
      c["switch_jump_mean"].get<double>());
  EXPECT_GT(c["frames"].get<int>(), 250);
  EXPECT_LT(c["cv"].get<double>(), 0.75 * b["cv"].get<double>());
  EXPECT_GT(b["switch_jump_mean"].get<double>(), 0.0);
  EXPECT_LT(c["switch_jump_mean"].get<double>(), 0.6 * b["switch_jump_mean"].get<double>());
}

// A wide-angle camera end to end: the simulator's fisheye (equidistant,
// 150 degrees across) writes its camera_info into the log, and the replay
// draws the robot where the lens projects its true pose (independently:
// OpenCV's cv::fisheye with the crop as a change of pixel coordinates).
TEST(ReplayFisheye, OriginMatchesTheLensProjectionOfTheTruth) {
  SimSettings settings;
  settings.duration = 12.0;
  settings.seed = 1;
  settings.lens = SimSettings::Lens::kFisheye;
  settings.horizontal_fov = 150.0 * M_PI / 180.0;
  Simulator sim(settings);
  const fs::path dir = test::scratchPath("spir_fisheye");
  fs::remove_all(dir);
  sim.writeLog(dir / "log");
  const Log log = readLog(dir / "log");
  ASSERT_EQ(log.camera.distortion().model, DistortionModel::kEquidistant);
  ReplayOptions o;
  o.log = dir / "log";
  o.out = dir / "out";
  o.link = linkNamed("ideal");
  o.width = 640;
  o.height = 480;
  o.fps = 5.0;
  runReplay(o);
  const auto [checked, worst] = originErrors(readFramesCsv(o.out / "frames.csv"), sim,
                                             log.robot.robot_T_camera, log.camera, o, true);
  std::printf("fisheye: %d frames checked, worst origin error %.4f px\n", checked, worst);
  EXPECT_GT(checked, 25);  // of 61 frames: the first image arrives, then every frame has one
  EXPECT_LT(worst, 0.01);
  fs::remove_all(dir);
}

// --robot takes the file a user has: here the Husky's URDF (real data),
// drawn over the log's images with its own body box and wheel geometry.
TEST_F(Replay, DrawsTheRobotAUrdfDescribes) {
  SPIR_REQUIRE_SHARED_DATA("husky/urdf/husky.urdf");
  ReplayOptions o = options(Condition::kSpir);
  o.out += "_husky";
  fs::remove_all(o.out);
  o.robot = test::sharedData() / "husky/urdf/husky.urdf";
  o.fps = 2.0;
  runReplay(o);
  int drawn = 0;
  for (const FramesCsvRecord& row : readFrames(o.out / "frames.csv")) {
    if (!row.at("robot_px").empty() && std::stoi(row.at("robot_px")) > 0) ++drawn;
  }
  EXPECT_GT(drawn, 40);
  o.robot = o.out / "absent.urdf";
  try {
    runReplay(o);
    ADD_FAILURE() << "a missing --robot file was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("--robot: "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("absent.urdf"), std::string::npos) << e.what();
  }
}

// docs/spec.md §9 on the shared drive (typical disturbance, the paper's link): the
// received pose is half a second behind; predicted from the commands, the
// drawn robot is where the truth is, within the disturbance.
TEST_F(Replay, PredictionFromCommandsCutsTheDrawnPoseError) {
  ReplayOptions o = options(Condition::kSpir);
  o.width = 320;
  o.height = 240;
  const nlohmann::json off = runReplay(o)["truth_error"];
  o = options(Condition::kSpirPredict);
  o.width = 320;
  o.height = 240;
  const nlohmann::json summary = runReplay(o);
  const nlohmann::json predicted = summary["truth_error"];
  EXPECT_GT(summary["commands"]["pushed"].get<int>(), 900);
  EXPECT_EQ(summary["commands"]["rejected"].get<int>(), 0);
  EXPECT_GT(predicted["frames"].get<int>(), 350);
  EXPECT_GT(off["position_m"]["mean"].get<double>(), 0.4);
  const double off_p95 = off["position_m"]["p95"];
  const double p95 = predicted["position_m"]["p95"];
  EXPECT_LT(p95, 0.25);
  EXPECT_LT(p95, off_p95 / 5.0);
  EXPECT_LT(predicted["screen_px"]["p95"].get<double>(), off["screen_px"]["p95"].get<double>());
  std::printf("drawn-minus-true position p95: %.3f m unpredicted, %.3f m predicted\n", off_p95,
              p95);
  // Every SPIR row names its prediction and the truth it was measured against.
  const auto rows = readFrames(o.out / "frames.csv");
  int measured = 0;
  for (const auto& r : rows) {
    if (r.at("record_id").empty()) continue;
    EXPECT_EQ(r.at("prediction"), "commands");
    const double dx = std::stod(r.at("robot_x")) - std::stod(r.at("true_x"));
    const double dy = std::stod(r.at("robot_y")) - std::stod(r.at("true_y"));
    EXPECT_NEAR(std::hypot(dx, dy), std::stod(r.at("err_pos")), 2e-4);
    ++measured;
  }
  EXPECT_GT(measured, 350);
}

TEST_F(Replay, SummaryReportsDriveAndFrameTimes) {
  ReplayOptions o = options(Condition::kSpir);
  o.stills_every = 200;
  const nlohmann::json s = runReplay(o);
  EXPECT_EQ(s["frames"].get<int>(), 401);
  // The wheels turn at the commanded 1 m/s; the ground sees them slip.
  const SimSettings& sim = sim_->settings();
  EXPECT_NEAR(s["drive"]["average_speed_mps"].get<double>(),
              sim.speed * (1.0 - sim.disturbance.slip), 0.01);
  EXPECT_LT(s["drive"]["position_error"]["mean_m"].get<double>(), 0.3);
  EXPECT_GT(s["drive"]["position_error"]["sum_m"].get<double>(), 0.0);
  EXPECT_GT(s["records"]["received"].get<int>(), 20);
  EXPECT_EQ(s["records"]["rejected"].get<int>(), 0);
  EXPECT_LE(s["frame_ms"]["p50"].get<double>(), s["frame_ms"]["p99"].get<double>());
  EXPECT_TRUE(fs::is_regular_file(o.out / "stills" / "C_000200.png"));
}

// Options and logs that cannot finish are refused before
// any work, with the option and its range.
TEST_F(Replay, OptionsOutOfRangeAreRefusedUpFront) {
  const auto refusal = [](const ReplayOptions& o) -> std::string {
    try {
      runReplay(o);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "(accepted)";
  };
  ReplayOptions o = options(Condition::kSpir);
  o.fps = 1e9;
  EXPECT_NE(refusal(o).find("--fps must lie in [0.01, 1000]"), std::string::npos);
  o = options(Condition::kSpir);
  o.width = o.height = 40000;
  EXPECT_NE(refusal(o).find("--size: each side must lie in [16, 8192] px"), std::string::npos);
  o.width = 320;
  o.height = 15;
  EXPECT_NE(refusal(o).find("--size"), std::string::npos);
  EXPECT_FALSE(fs::exists(o.out / "frames.csv"));  // nothing started

  // A final stamp of 1e10 s: more frames than any replay renders.
  const fs::path dir = test::scratchPath("spir_replay_test_far");
  fs::remove_all(dir);
  fs::copy(log_dir_, dir, fs::copy_options::recursive);
  std::ofstream(dir / "poses.csv", std::ios::app) << "1e10,0,0,0,0,0,0,1,0,0\n";
  o = options(Condition::kSpir);
  o.log = dir;
  EXPECT_NE(refusal(o).find("more than the 10000000 a replay renders"), std::string::npos);
  // Small but valid sizes render (OpenCV used to fail inside below 320x20).
  o = options(Condition::kSpir);
  o.width = 320;
  o.height = 16;
  o.fps = 1.0;
  EXPECT_EQ(runReplay(o)["frames"].get<int>(), 41);
}

// The replay decoded log images with cv::imread, so it
// showed what the engine would refuse. The log's bytes now go through the
// engine's validation, and every refusal is counted by reason.
TEST_F(Replay, LogImagesPassTheEnginesValidation) {
  const fs::path dir = test::scratchPath("spir_replay_test_hostile");
  fs::remove_all(dir);
  fs::copy(log_dir_, dir, fs::copy_options::recursive);
  const std::vector<std::uint8_t> good =
      readImageBytes({0, {}, dir / "images" / "000010.jpg", {}, {}, 0});
  {  // truncated
    std::ofstream out(dir / "images" / "000003.jpg", std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(good.data()), 3000);
  }
  cv::imwrite((dir / "png.png").string(), test::testCard(64, 48));  // a PNG renamed .jpg
  fs::copy_file(dir / "png.png", dir / "images" / "000004.jpg",
                fs::copy_options::overwrite_existing);
  std::vector<std::uint8_t> huge = good;  // a header that says 30000x30000
  for (std::size_t i = 2; i + 9 < huge.size(); ++i) {
    if (huge[i] == 0xFF && huge[i + 1] == 0xC0) {
      huge[i + 5] = huge[i + 7] = 0x75;
      huge[i + 6] = huge[i + 8] = 0x30;
      break;
    }
  }
  std::ofstream(dir / "images" / "000005.jpg", std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(huge.data()), static_cast<std::streamsize>(huge.size()));
  ReplayOptions o = options(Condition::kSpir, "ideal");
  o.log = dir;
  const nlohmann::json records = runReplay(o)["records"];
  EXPECT_EQ(records["rejected_in_log"].get<int>(), 3) << records.dump();
  EXPECT_EQ(records["rejected"].get<int>(), 3);
  const nlohmann::json& reasons = records["rejected_by_reason"];
  EXPECT_EQ(reasons.value("corrupt or truncated JPEG data", 0), 1) << reasons.dump();
  EXPECT_EQ(reasons.value("not a JPEG (no SOI marker)", 0), 1) << reasons.dump();
  EXPECT_EQ(reasons.value("JPEG dimensions beyond the limit", 0), 1) << reasons.dump();
}

// The position error scanned the whole centre line per
// pose (a 2.6M-row poses.csv did not finish). The grid search is exact.
// The link scenarios of samples/spir_replay/faults through the replay of the
// shared drive (the paper-spir link underneath: images every 1.4 s, 1.9 s late; poses
// every 0.02 s, 0.5 s late; clocks aligned, so a frame's t is robot time).
class LinkFaults : public Replay {
 protected:
  static constexpr double kFrame = 0.05;  // s, at 20 fps
  struct Result {
    nlohmann::json summary;
    std::vector<FramesCsvRecord> rows;
  };

  static Result replay(const std::string& scenario) {
    ReplayOptions o = options(Condition::kSpir, "", "fault_" + scenario);
    o.width = 320;
    o.height = 240;
    o.fps = 1.0 / kFrame;
    o.link = loadLinkScenario(fs::path(SPIR_FAULTS_DIR) / (scenario + ".yaml"));
    Result r;
    r.summary = runReplay(o);
    r.rows = readFrames(o.out / "frames.csv");
    EXPECT_EQ(r.summary["link"], o.link->link.name);
    return r;
  }

  static double at(const FramesCsvRecord& row, const char* column) {
    return std::stod(row.at(column));
  }

  // The HUD says STALE exactly when the documented thresholds say so
  // (StaleLimits: pose older than 1.5 s, newest image older than 6 s).
  static void expectStaleFollowsTheThresholds(const Result& r) {
    const StaleLimits thresholds;
    int checked = 0;
    for (const auto& row : r.rows) {
      if (row.at("record_id").empty()) continue;
      const double t = at(row, "t");
      const double pose_age = t - at(row, "pose_stamp");
      const double image_age = t - at(row, "newest_image_stamp");
      if (std::abs(pose_age - thresholds.pose_after) < 1e-3 ||
          std::abs(image_age - thresholds.image_after) < 1e-3) {
        continue;  // on the threshold, to the CSV's 4 decimals
      }
      const bool expected = pose_age > thresholds.pose_after || image_age > thresholds.image_after;
      EXPECT_EQ(row.at("stale") == "1", expected) << "t " << t;
      ++checked;
    }
    EXPECT_GT(checked, 500);
  }

  static std::uint64_t count(const nlohmann::json& reasons, const std::string& reason) {
    return reasons.contains(reason) ? reasons[reason].get<std::uint64_t>() : 0;
  }
};

TEST_F(LinkFaults, AllScenarioFilesParse) {
  int files = 0;
  for (const auto& entry : fs::directory_iterator(SPIR_FAULTS_DIR)) {
    EXPECT_NO_THROW(loadLinkScenario(entry.path())) << entry.path();
    ++files;
  }
  EXPECT_EQ(files, 5);
}

// 10 s without a message: STALE within one frame of the pose threshold after
// the last pose, the pose back within its latency of the end, and STALE gone
// within one image interval (plus the image latency) of it.
TEST_F(LinkFaults, OutageGoesStaleOnTimeAndRecovers) {
  const Result r = replay("outage_10s");
  double last_before = 0.0;
  for (const RobotState& s : readLog(log_dir_).poses) {
    if (toSeconds(s.stamp) < 15.0) last_before = std::max(last_before, toSeconds(s.stamp));
  }
  std::optional<double> first_stale, pose_back, last_stale;
  for (const auto& row : r.rows) {
    const double t = at(row, "t");
    if (t > 15.0 && row.at("stale") == "1") {  // (before the first arrivals, too)
      if (!first_stale) first_stale = t;
      last_stale = t;
    }
    if (!pose_back && !row.at("pose_stamp").empty() && at(row, "pose_stamp") >= 25.0) pose_back = t;
  }
  ASSERT_TRUE(first_stale && pose_back && last_stale);
  const double threshold = StaleLimits{}.pose_after;
  EXPECT_GT(*first_stale - last_before, threshold);
  EXPECT_LE(*first_stale - last_before, threshold + kFrame + 1e-6);
  EXPECT_LE(*pose_back, 25.0 + 0.02 + 0.5 + kFrame + 1e-6);
  EXPECT_LT(*last_stale, 25.0 + 1.4 + 1.9 + kFrame);
  expectStaleFollowsTheThresholds(r);
  const nlohmann::json& link = r.summary["link_stats"];
  EXPECT_EQ(link["poses"]["lost"], 500);  // 10 s at 50 Hz
  EXPECT_GE(link["images"]["lost"].get<int>(), 7);
  EXPECT_EQ(r.summary["records"]["rejected"], 0);
  EXPECT_EQ(r.summary["poses"]["rejected"], 0);
}

TEST_F(LinkFaults, ThirtyPercentLossIsAbsorbed) {
  const Result r = replay("loss_30");
  const nlohmann::json& poses = r.summary["link_stats"]["poses"];
  const double kept = poses["delivered"].get<double>() / poses["sent"].get<double>();
  EXPECT_NEAR(kept, 0.7, 0.03);
  const nlohmann::json& images = r.summary["link_stats"]["images"];
  EXPECT_EQ(r.summary["poses"]["received"].get<int>(),
            poses["delivered"].get<int>() - poses["arrived_after_end"].get<int>());
  EXPECT_EQ(r.summary["records"]["received"].get<int>(),
            images["delivered"].get<int>() - images["arrived_after_end"].get<int>());
  EXPECT_EQ(r.summary["frames"].get<int>(), static_cast<int>(r.rows.size()));
  expectStaleFollowsTheThresholds(r);
}

// Copies are rejected as duplicates and counted, one for one with the link's.
TEST_F(LinkFaults, DuplicatesAreCountedByReason) {
  const Result r = replay("duplicates");
  const nlohmann::json& link = r.summary["link_stats"];
  ASSERT_GT(link["images"]["duplicated"].get<int>(), 0);
  ASSERT_GT(link["poses"]["duplicated"].get<int>(), 100);
  // Every copy that arrived before the replay ended (its last arrivals may
  // be copies or originals: between the two counts).
  for (const char* stream : {"images", "poses"}) {
    const nlohmann::json& rejected =
        std::string(stream) == "images" ? r.summary["records"] : r.summary["poses"];
    const std::string reason = std::string(stream) == "images" ? toString(RecordInsert::kDuplicate)
                                                               : toString(StateInsert::kDuplicate);
    const std::uint64_t duplicated = link[stream]["duplicated"].get<std::uint64_t>();
    const std::uint64_t late = link[stream]["arrived_after_end"].get<std::uint64_t>();
    const std::uint64_t counted = count(rejected["rejected_by_reason"], reason);
    EXPECT_LE(counted, duplicated) << stream;
    EXPECT_GE(counted + late, duplicated) << stream;
    EXPECT_EQ(rejected["rejected"].get<std::uint64_t>(), counted) << stream;  // nothing else
  }
  EXPECT_EQ(r.summary["stale_frames"], 0);
}

// Overtaken messages are taken in stamp order: nothing refused, and the
// newest pose shown never goes back in time.
TEST_F(LinkFaults, ReorderedMessagesAreTakenInStampOrder) {
  const Result r = replay("reorder");
  const nlohmann::json& link = r.summary["link_stats"];
  EXPECT_GT(link["images"]["reordered"].get<int>(), 0);
  EXPECT_GT(link["poses"]["reordered"].get<int>(), 100);
  EXPECT_EQ(r.summary["records"]["rejected"], 0);
  EXPECT_EQ(r.summary["poses"]["rejected"], 0);
  double newest = -1.0;
  for (const auto& row : r.rows) {
    if (row.at("pose_stamp").empty()) continue;
    EXPECT_GE(at(row, "pose_stamp"), newest) << "t " << row.at("t");
    newest = at(row, "pose_stamp");
  }
  expectStaleFollowsTheThresholds(r);
}

// The robot's clock steps an hour at 20 s: the first switch_after - 1 states
// of the new timeline are refused as far-future, the next one completes the
// jump, and the view follows within those 25 pose intervals plus the latency.
TEST_F(LinkFaults, ClockJumpIsFollowedAfterAConsistentRun) {
  const Result r = replay("clock_jump");
  const std::size_t run = PoseHistory::Options{}.switch_after;
  EXPECT_EQ(count(r.summary["poses"]["rejected_by_reason"], toString(StateInsert::kFarFuture)),
            run - 1);
  EXPECT_EQ(r.summary["poses"]["clock_jumps_followed"], 1);
  std::optional<double> followed;
  for (const auto& row : r.rows) {
    if (row.at("pose_stamp").empty()) continue;
    if (!followed && at(row, "pose_stamp") >= 3620.0) followed = at(row, "t");
    if (followed) {
      EXPECT_GE(at(row, "pose_stamp"), 3620.0) << "t " << row.at("t");
    }
  }
  ASSERT_TRUE(followed);
  EXPECT_LE(*followed, 20.0 + 0.5 + 0.02 * static_cast<double>(run) + kFrame + 1e-6);
  EXPECT_EQ(r.summary["stale_frames"], 0);
  for (const auto& row : r.rows) {
    if (at(row, "t") > 20.0) {
      EXPECT_FALSE(row.at("record_id").empty()) << "t " << row.at("t");
    }
  }
}

TEST(PolylineDistance, AgreesWithTheFullScanEverywhere) {
  const std::vector<Eigen::Vector2d> line = Course::drivingSchool().centreLine();
  const PolylineDistance distance(line);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> near(-70.0, 70.0), far(-5e5, 5e5);
  double worst = 0.0;
  for (int i = 0; i < 3000; ++i) {
    const Eigen::Vector2d p = i % 10 == 0 ? Eigen::Vector2d(far(rng), far(rng))
                                          : Eigen::Vector2d(near(rng), 0.6 * near(rng));
    worst = std::max(worst, std::abs(distance(p) - distanceToPolyline(line, p)));
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_THROW(PolylineDistance({{0.0, 0.0}}), std::invalid_argument);
}

TEST_F(Replay, BrokenLogFailsWithFileAndLine) {
  const fs::path dir = test::scratchPath("spir_replay_test_broken");
  fs::remove_all(dir);
  fs::copy(log_dir_, dir, fs::copy_options::recursive);
  fs::remove(dir / "images" / "000005.jpg");
  ReplayOptions o = options(Condition::kSpir);
  o.log = dir;
  try {
    runReplay(o);
    ADD_FAILURE() << "a log with a missing image replayed";
  } catch (const LogError& e) {
    EXPECT_EQ(std::string(e.what()),
              (dir / "images.csv").string() + ":7: image 'images/000005.jpg' is missing");
  }
}

// The zoom's promise over the default lap (the embedded scenario, the
// paper's link, condition C): at the paper's 640x480 and at 16:9 sizes the
// robot's drawn height over frames where it is drawn whole has a CV of at
// most 0.05 and no frame shows it over 1.3 times its median height. Near
// the lap's start every camera is right at the robot, and the view widens
// past the image (zoom below 1). At 10 display frames a second (spir_replay's
// 30 gives CV 0.0015 to 0.002 and max / median 1.00 to 1.01).
TEST(ReplayLap, TheRobotKeepsItsHeightAtEverySize) {
  const fs::path dir = test::scratchPath("spir_replay_lap");
  fs::remove_all(dir);
  Simulator(SimSettings{}).writeLog(dir / "log");
  for (const auto& [w, h] : {std::pair{640, 480}, {1280, 720}, {1920, 1080}}) {
    ReplayOptions o;
    o.log = dir / "log";
    o.out = dir / (std::to_string(w) + "x" + std::to_string(h));
    o.width = w;
    o.height = h;
    o.fps = 10.0;
    const nlohmann::json height = runReplay(o)["robot_height"];
    std::printf("%dx%d: height CV %.4f, max / median %.3f, min / median %.3f over %d frames\n", w,
                h, height["cv"].get<double>(), height["max_over_median"].get<double>(),
                height["min_over_median"].get<double>(), height["frames"].get<int>());
    EXPECT_GT(height["frames"].get<int>(), 2000) << w << "x" << h;
    EXPECT_LE(height["cv"].get<double>(), 0.05) << w << "x" << h;
    EXPECT_LE(height["max_over_median"].get<double>(), 1.3) << w << "x" << h;
    EXPECT_NEAR(height["median_px"].get<double>(), 0.25 * h, 0.01 * h) << "k = 0.25 of the view";
    // The view did widen past the image somewhere (else the test shows nothing new).
    double least = 1.0;
    for (const auto& row : readFramesCsv(o.out / "frames.csv")) {
      if (!row.at("zoom").empty()) least = std::min(least, std::stod(row.at("zoom")));
    }
    EXPECT_LT(least, 0.5) << w << "x" << h;
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace spir::samples
