// spir_robot and spir_station as two processes over Cyclone DDS on the
// loopback interface (CYCLONEDDS_URI, set here for this process and its
// children: samples/live/cyclonedds-loopback.xml), each test on its own DDS
// domain. Bounded: every process has a duration and
// is killed if it overruns.
#include "live/dds.h"
#include "live/messages.h"
#include "sim/course.h"
#include "test_support.h"

#include <spir/engine/jpeg.h>

#include <spir/log/frames_csv.h>
#include <spir/log/log.h>
#include <spir/log/mcap_log.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace spir::live {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// One child process, killed if still running when destroyed.
class Process {
 public:
  explicit Process(std::vector<std::string> argv) {
    std::vector<char*> args;
    for (std::string& a : argv) args.push_back(a.data());
    args.push_back(nullptr);
    if (posix_spawn(&pid_, args[0], nullptr, nullptr, args.data(), environ) != 0) pid_ = -1;
  }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;
  ~Process() {
    if (pid_ > 0 && !done_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  bool started() const { return pid_ > 0; }
  void kill() {
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
    done_ = true;
  }
  /// The exit code, or -1 when it had to be killed after `timeout_s`.
  int wait(double timeout_s) {
    const Clock::time_point end = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                     std::chrono::duration<double>(timeout_s));
    while (Clock::now() < end) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        done_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    kill();
    return -1;
  }

 private:
  pid_t pid_ = -1;
  bool done_ = false;
};

// A domain no other test process uses at the same time.
std::string domain() {
  return std::to_string(10 + ::getpid() % 200);
}

std::vector<std::string> station(const fs::path& out, double duration) {
  return {SPIR_STATION,  "--offscreen",
          "--driver",    "pursuit",
          "--condition", "D",
          "--size",      "320x240",
          "--fps",       "15",
          "--domain",    domain(),
          "--duration",  std::to_string(duration),
          "--out",       out.string()};
}

std::vector<std::string> robot(const fs::path& out, double duration,
                               const std::string& clock_offset = "0") {
  return {SPIR_ROBOT, "--domain",   domain(),         "--duration", std::to_string(duration),
          "--out",    out.string(), "--clock-offset", clock_offset};
}

nlohmann::json readJson(const fs::path& file) {
  std::ifstream in(file);
  if (!in) return {};
  return nlohmann::json::parse(in, nullptr, false);
}

// The true robot-minus-station offset of a robot on this machine: its wall
// clock (plus what it was told to add) against the station's steady clock.
double trueOffset(double added) {
  const double wall =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  return wall + added - toSeconds(StationClock::now());
}

class LiveLink : public testing::Test {
 protected:
  void SetUp() override {
    ::setenv("CYCLONEDDS_URI", "file://" SPIR_LOOPBACK_CONFIG, 1);
    dir_ = test::scratchPath(
        "spir_live_" + std::string(testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  fs::path dir_;
};

TEST_F(LiveLink, ThirtySecondsOfDrivingOverThePapersLink) {
  Process s(station(dir_ / "station", 36.0));
  Process r(robot(dir_ / "robot", 33.0, "1000"));
  ASSERT_TRUE(s.started() && r.started());
  EXPECT_EQ(r.wait(60.0), 0);
  EXPECT_EQ(s.wait(30.0), 0);
  const nlohmann::json st = readJson(dir_ / "station" / "summary.json");
  const nlohmann::json ro = readJson(dir_ / "robot" / "summary.json");
  ASSERT_TRUE(st.is_object() && ro.is_object());

  // The paper's link: states every 0.02 s, 0.5 s late; images every 1.4 s, 1.9 s late.
  EXPECT_NEAR(st["states"]["rate_hz"].get<double>(), 50.0, 2.5);
  EXPECT_GT(st["states"]["stored"].get<int>(), 25 * 50);
  EXPECT_NEAR(st["states"]["age_at_arrival_s"]["p50"].get<double>(), 0.5, 0.05);
  // The link takes an image every 1.4 s at most, and everything the robot
  // offered arrived (but what was still in flight at the end, or came before
  // the clock was known). A camera slower than the link (under a sanitizer,
  // say) sets the pace, and an image is offered once rendered and encoded.
  // A capture waits for the one before it to be encoded, then for the link's
  // next slot: at worst one image per (1.4 s + the robot's own render and
  // encode time), which under TSan beside the study's tests on two cores was
  // over a second (11 images in 33 s failed a bound of one per 2.8 s).
  const double ran = ro["ran_s"].get<double>();
  const double offered = ro["images"]["offered"].get<double>();
  const double processing = ro["images"]["capture_to_offer_p50_s"].get<double>();
  EXPECT_GT(processing, 0.0);
  EXPECT_LE(offered, ran / 1.4 + 1.0);
  EXPECT_GE(offered, 0.5 * ran / (1.4 + processing));
  EXPECT_LE(st["images"]["stored"].get<double>(), offered);
  EXPECT_GE(st["images"]["stored"].get<double>(), offered - 3.0);
  EXPECT_LE(st["images"]["rate_hz"].get<double>(), 1.05 / 1.4);
  EXPECT_NEAR(st["images"]["age_at_arrival_s"]["p50"].get<double>(), 1.9 + processing, 0.08);
  // The round trip found the robot's clock, 1000 s off its wall clock.
  EXPECT_NEAR(st["clock"]["offset_s"].get<double>(), trueOffset(1000.0), 0.05);
  EXPECT_EQ(st["clock"]["robot_sessions"].get<int>(), 1);
  // Frames with a background for most of the drive.
  EXPECT_GT(st["frames_with_background"].get<double>(), 0.7 * st["frames"].get<double>());
  const std::vector<FramesCsvRecord> frames = readFramesCsv(dir_ / "station" / "frames.csv");
  EXPECT_EQ(static_cast<int>(frames.size()), st["frames"].get<int>());

  // The robot drove the course by the station's commands alone.
  // Every command sent while the robot lived reached it (reliable), discovery aside.
  const double sent = st["commands"]["sent"].get<double>();
  EXPECT_GT(ro["commands"]["applied"].get<double>(),
            0.75 * sent * ro["ran_s"].get<double>() / st["ran_s"].get<double>());
  EXPECT_EQ(sent, st["frames"].get<double>() + 1.0);  // one a frame, and a stop at the end
  EXPECT_EQ(ro["commands"]["refused"].get<int>(), 0);
  EXPECT_GT(ro["drive"]["distance_m"].get<double>(), 20.0);
  EXPECT_LT(ro["drive"]["off_centre_line_max_m"].get<double>(), 1.0);

  // Its true drive is a session log spir_replay can play.
  const Log log = readLog(dir_ / "robot" / "log");
  EXPECT_NEAR(static_cast<double>(log.poses.size()), 50.0 * ro["ran_s"].get<double>(), 5.0);
  EXPECT_EQ(log.commands.size(), ro["commands"]["applied"].get<std::size_t>());
  EXPECT_GE(log.images.size(), ro["images"]["published"].get<std::size_t>());
  EXPECT_EQ(log.centre_line.size(), samples::Course::drivingSchool().centreLine().size());
}

TEST_F(LiveLink, TheStationShowsStaleWhenTheRobotDiesAndRecoversWithANewOne) {
  const Clock::time_point t0 = Clock::now();
  Process s(station(dir_ / "station", 40.0));
  Process first(robot(dir_ / "first", 60.0));
  ASSERT_TRUE(s.started() && first.started());
  std::this_thread::sleep_for(std::chrono::seconds(12));
  first.kill();
  const double killed = std::chrono::duration<double>(Clock::now() - t0).count();
  std::this_thread::sleep_for(std::chrono::seconds(9));
  Process second(robot(dir_ / "second", 15.0));
  const double restarted = std::chrono::duration<double>(Clock::now() - t0).count();
  ASSERT_TRUE(second.started());
  EXPECT_EQ(second.wait(40.0), 0);
  EXPECT_EQ(s.wait(30.0), 0);
  const nlohmann::json st = readJson(dir_ / "station" / "summary.json");
  ASSERT_TRUE(st.is_object());
  EXPECT_EQ(st["clock"]["robot_sessions"].get<int>(), 2);

  // The station's t runs from its own start, within a second of t0.
  int stale_in_gap = 0;
  int frames_in_gap = 0;
  int fresh_after = 0;
  for (const FramesCsvRecord& f : readFramesCsv(dir_ / "station" / "frames.csv")) {
    const double t = std::stod(f.at("t"));
    if (t > killed + 3.0 && t < restarted - 1.0) {
      ++frames_in_gap;
      stale_in_gap += f.at("stale") == "1";
    }
    if (t > restarted + 6.0 && t < restarted + 14.0) fresh_after += f.at("stale") == "0";
  }
  // Its own frame rate over the run (below the 15 asked for under a sanitizer
  // on two busy cores): it kept that pace without a robot, said STALE, and the
  // new robot's data brought it back.
  const double fps = st["frames"].get<double>() / st["ran_s"].get<double>();
  const double gap = (restarted - 1.0) - (killed + 3.0);
  EXPECT_GT(fps, 5.0);
  EXPECT_GT(frames_in_gap, 0.6 * fps * gap);
  EXPECT_EQ(stale_in_gap, frames_in_gap);
  EXPECT_GT(fresh_after, 0.6 * fps * 8.0);
  EXPECT_GE(st["stale_recoveries"].get<int>(), 2);
}

TEST_F(LiveLink, HostileMessagesAreRefusedAndCountedTheViewGoesOn) {
  Process s(station(dir_ / "station", 24.0));
  Process r(robot(dir_ / "robot", 22.0));
  ASSERT_TRUE(s.started() && r.started());
  std::this_thread::sleep_for(std::chrono::seconds(8));
  {
    // A second publisher on the robot's topics, as a broken or hostile node
    // would be, whose own DDS takes samples up to 64 MiB (the station's 17).
    std::ifstream in(SPIR_LOOPBACK_CONFIG);
    std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    xml.replace(xml.find("17MiB"), 5, "64MiB");
    std::ofstream(dir_ / "sender.xml") << xml;
    ::setenv("CYCLONEDDS_URI", ("file://" + (dir_ / "sender.xml").string()).c_str(), 1);
    Participant p(static_cast<std::uint32_t>(std::stoul(domain())));
    const Topics topics = topicsFor();
    Writer<sensor_msgs_msg_dds__CompressedImage_> images(
        p, sensor_msgs_msg_dds__CompressedImage__desc, topics.images, StreamQos::kImages);
    Writer<nav_msgs_msg_dds__Odometry_> states(p, nav_msgs_msg_dds__Odometry__desc, topics.states,
                                               StreamQos::kStates);
    std::this_thread::sleep_for(std::chrono::seconds(2));  // discovery
    const double wall =
        std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
    // A JPEG of the robot camera's size, cut off after its first third; stamped
    // a second ago, where the station holds the robot's poses.
    std::vector<std::uint8_t> garbage = encodeJpeg(test::testCard(640, 480), 80);
    garbage.resize(garbage.size() / 3);
    char png[] = "png";
    for (int i = 0; i < 5; ++i) {
      images.write(encodeImage(wall - 1.0 + 0.01 * i, garbage));
      std::this_thread::sleep_for(std::chrono::milliseconds(150));
      sensor_msgs_msg_dds__CompressedImage_ other = encodeImage(wall - 0.5 + 0.01 * i, garbage);
      other.format = png;
      images.write(other);
      std::this_thread::sleep_for(std::chrono::milliseconds(150));
      RobotState bad;
      bad.world_T_robot.translation().x() = std::numeric_limits<double>::quiet_NaN();
      states.write(encodeOdometry(bad, wall + 0.01 * i, Kinematics{}));
      nav_msgs_msg_dds__Odometry_ stamp = encodeOdometry(RobotState{}, wall, Kinematics{});
      stamp.header.stamp.nanosec = 1'500'000'000u;
      states.write(stamp);
      states.write(encodeOdometry(RobotState{}, wall + 1e6, Kinematics{}));  // far future
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    // 20 MiB: beyond the configuration's MaxSampleSize, dropped by DDS itself.
    const std::vector<std::uint8_t> huge(std::size_t{20} << 20, 0xFF);
    images.write(encodeImage(wall, huge));
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    images.write(encodeImage(wall - 0.5, garbage));  // the next one shows the gap
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
  }
  EXPECT_EQ(r.wait(40.0), 0);
  EXPECT_EQ(s.wait(30.0), 0);
  const nlohmann::json st = readJson(dir_ / "station" / "summary.json");
  ASSERT_TRUE(st.is_object());
  const nlohmann::json& images = st["images"]["rejected_by_reason"];
  const nlohmann::json& states = st["states"]["rejected_by_reason"];
  EXPECT_GE(images.value("unsupported_format_png", 0), 4) << images.dump();
  EXPECT_GE(images.value(toString(RecordInsert::kCorruptData), 0), 4) << images.dump();
  EXPECT_GE(states.value("bad_stamp", 0), 1) << states.dump();
  // The 20 MiB image DDS dropped for its size is counted too.
  EXPECT_EQ(st["images"]["dds_dropped"]["oversize"].get<int>(), 1) << st["images"].dump();
  EXPECT_GE(states.value(toString(StateInsert::kNonFinitePose), 0), 1) << states.dump();
  EXPECT_GE(states.value(toString(StateInsert::kFarFuture), 0), 1) << states.dump();
  // The robot's own data went on being shown.
  EXPECT_GT(st["frames_with_background"].get<double>(), 0.6 * st["frames"].get<double>());
  EXPECT_NEAR(st["states"]["rate_hz"].get<double>(), 50.0, 3.0);
  int fresh_late = 0;
  for (const FramesCsvRecord& f : readFramesCsv(dir_ / "station" / "frames.csv")) {
    if (std::stod(f.at("t")) > 16.0 && !f.at("record_id").empty())
      fresh_late += f.at("stale") == "0";
  }
  // Fresh frames from 16 s to the robot's end (22 s), at the station's own pace.
  const double fps = st["frames"].get<double>() / st["ran_s"].get<double>();
  EXPECT_GT(fresh_late, 0.6 * fps * 5.0);
}

// --- A stock ROS 2 robot: tests/stock_robot, which runs no spir code -------

std::vector<std::vector<double>> readCsvNumbers(const fs::path& file) {
  std::vector<std::vector<double>> rows;
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::size_t at = 0;
    while (at <= line.size()) {
      const std::size_t comma = std::min(line.find(',', at), line.size());
      row.push_back(std::stod(line.substr(at, comma - at)));
      at = comma + 1;
    }
    rows.push_back(row);
  }
  return rows;
}

// The emulator's truth (wall_s, x, y, yaw) at time t, linearly between samples.
std::optional<Eigen::Vector3d> truthAt(const std::vector<std::vector<double>>& truth, double t) {
  const auto it = std::lower_bound(truth.begin(), truth.end(), t,
                                   [](const std::vector<double>& r, double v) { return r[0] < v; });
  if (it == truth.begin() || it == truth.end()) return std::nullopt;
  const std::vector<double>& b = *it;
  const std::vector<double>& a = *(it - 1);
  const double u = (t - a[0]) / (b[0] - a[0]);
  return Eigen::Vector3d(a[1] + u * (b[1] - a[1]), a[2] + u * (b[2] - a[2]),
                         a[3] + u * (b[3] - a[3]));
}

std::vector<std::string> stockRobot(const fs::path& out, double duration,
                                    std::vector<std::string> extra) {
  std::vector<std::string> argv{SPIR_STOCK_ROBOT,         "--domain", domain(),    "--duration",
                                std::to_string(duration), "--out",    out.string()};
  argv.insert(argv.end(), extra.begin(), extra.end());
  return argv;
}

std::vector<std::string> stockStation(const fs::path& out, double duration,
                                      std::vector<std::string> extra) {
  std::vector<std::string> argv{SPIR_STATION,  "--offscreen",
                                "--driver",    "pursuit",
                                "--condition", "C",
                                "--size",      "320x240",
                                "--fps",       "15",
                                "--domain",    domain(),
                                "--duration",  std::to_string(duration),
                                "--out",       out.string()};
  argv.insert(argv.end(), extra.begin(), extra.end());
  return argv;
}

class StockRobot : public LiveLink {};

// The emulator behind the paper's link latency (states 0.5 s, images 1.9 s
// late, one image per 1.4 s), with default-QoS odometry, sensor-data images,
// its own type information, Twist commands and no probe answers.
TEST_F(StockRobot, TheStationDrawsARobotThatRunsNoSpirCode) {
  fs::create_directories(dir_ / "robot");
  Process s(stockStation(dir_ / "station", 22.0, {}));
  Process r(stockRobot(dir_ / "robot", 22.0,
                       {"--state-delay", "0.5", "--image-delay", "1.9", "--image-interval", "1.4",
                        "--camera-info-change-at", "12"}));
  ASSERT_TRUE(s.started() && r.started());
  EXPECT_EQ(r.wait(40.0), 0);
  EXPECT_EQ(s.wait(30.0), 0);
  const nlohmann::json st = readJson(dir_ / "station" / "summary.json");
  const nlohmann::json em = readJson(dir_ / "robot" / "emulator.json");
  ASSERT_TRUE(st.is_object() && em.is_object());

  // It described itself on topics: the URDF (skid steer), camera_info, the mount.
  const nlohmann::json& robot = st["robot"];
  EXPECT_TRUE(robot["complete"].get<bool>()) << robot.dump();
  EXPECT_EQ(robot["robot_description"]["drive"], "skid_steer");
  EXPECT_EQ(robot["robot_description"]["source"], "topic");
  EXPECT_EQ(robot["camera_frame"], "camera_optical_frame");
  EXPECT_NEAR(robot["tf_static"]["robot_T_camera_xyz"][2].get<double>(), 1.2, 1e-9);
  // The camera_info change took effect (fx 400 -> 300).
  EXPECT_GE(robot["camera_info"]["changes"].get<int>(), 1);
  EXPECT_DOUBLE_EQ(robot["camera_info"]["current"]["fx"].get<double>(), 300.0);
  // No probe answers: synced, and the passive check sees the link's 0.5 s.
  EXPECT_EQ(st["clock"]["mode"], "synced");
  EXPECT_EQ(st["clock"]["exchanges"].get<int>(), 0);
  EXPECT_NEAR(st["clock"]["lowest_state_delay_s"].get<double>(), 0.5, 0.05);
  EXPECT_EQ(st["clock"]["warning"], "");
  EXPECT_NEAR(st["states"]["age_at_arrival_s"]["p50"].get<double>(), 0.5, 0.05);
  EXPECT_NEAR(st["images"]["age_at_arrival_s"]["p50"].get<double>(), 1.9, 0.1);

  // The first frame drawn over a background within 3 s of the first image.
  const std::vector<FramesCsvRecord> frames = readFramesCsv(dir_ / "station" / "frames.csv");
  const double start_wall = st["start_wall_s"].get<double>();
  double first_drawn = -1.0;
  for (const FramesCsvRecord& f : frames) {
    if (!f.at("record_id").empty() && f.at("record_id") != "0") {
      first_drawn = start_wall + std::stod(f.at("t"));
      break;
    }
  }
  ASSERT_GT(first_drawn, 0.0);
  const double first_image = em["first_image_wall_s"].get<double>();
  EXPECT_LT(first_drawn - first_image, 3.0);
  EXPECT_GT(first_drawn, first_image - 0.05);

  // The drawn pose follows the emulator's: condition C draws the newest
  // received pose, which must be the emulator's pose at that stamp.
  const std::vector<std::vector<double>> truth = readCsvNumbers(dir_ / "robot" / "truth.csv");
  double worst = 0.0;
  int compared = 0;
  for (const FramesCsvRecord& f : frames) {
    if (f.at("pose_stamp").empty() || f.at("robot_x").empty()) continue;
    const std::optional<Eigen::Vector3d> at = truthAt(truth, std::stod(f.at("pose_stamp")));
    if (!at || f.at("record_id").empty() || f.at("record_id") == "0") continue;
    const double dx = std::stod(f.at("robot_x")) - at->x();
    const double dy = std::stod(f.at("robot_y")) - at->y();
    worst = std::max(worst, std::hypot(dx, dy));
    ++compared;
  }
  EXPECT_GT(compared, 100);
  EXPECT_LT(worst, 0.01);  // m: frames.csv keeps 0.1 mm, odometry is interpolated at 50 Hz
  EXPECT_GT(st["frames_with_background"].get<double>(), 0.6 * st["frames"].get<double>());

  // Commands arrived as Twist (no stamp), about one a station frame.
  const std::vector<std::vector<double>> commands = readCsvNumbers(dir_ / "robot" / "commands.csv");
  EXPECT_GT(static_cast<double>(commands.size()), 0.7 * st["commands"]["sent"].get<double>());
  EXPECT_TRUE(std::all_of(commands.begin(), commands.end(),
                          [](const std::vector<double>& c) { return c[3] == 0.0; }));
  EXPECT_TRUE(std::any_of(commands.begin(), commands.end(),
                          [](const std::vector<double>& c) { return c[1] > 0.5; }));
}

// ros2_control's TwistStamped, a peer that sends no type information (as
// rmw_cyclonedds), and odometry on a remapped topic.
TEST_F(StockRobot, TwistStampedARemappedTopicAndAPeerWithoutTypeInformation) {
  fs::create_directories(dir_ / "robot");
  Process s(stockStation(
      dir_ / "station", 12.0,
      {"--command-type", "twist-stamped", "--topic", "odom:=/wheel/odom", "--clock", "synced"}));
  Process r(stockRobot(
      dir_ / "robot", 12.0,
      {"--command-type", "twist-stamped", "--no-type-info", "--odom-topic", "rt/wheel/odom"}));
  ASSERT_TRUE(s.started() && r.started());
  EXPECT_EQ(r.wait(30.0), 0);
  EXPECT_EQ(s.wait(30.0), 0);
  const nlohmann::json st = readJson(dir_ / "station" / "summary.json");
  ASSERT_TRUE(st.is_object());
  EXPECT_TRUE(st["robot"]["complete"].get<bool>()) << st["robot"].dump();
  EXPECT_EQ(st["clock"]["mode"], "synced");
  EXPECT_GT(st["states"]["stored"].get<int>(), 8 * 45);
  EXPECT_EQ(st["states"]["rejected_by_reason"].value("before_clock_sync", 0), 0);
  EXPECT_GT(st["frames_with_background"].get<double>(), 0.5 * st["frames"].get<double>());
  const std::vector<std::vector<double>> commands = readCsvNumbers(dir_ / "robot" / "commands.csv");
  EXPECT_GT(static_cast<double>(commands.size()), 0.7 * st["commands"]["sent"].get<double>());
  for (const std::vector<double>& c : commands) {
    EXPECT_NEAR(c[3], c[0], 0.5) << "a TwistStamped's stamp is the station's time, synced";
  }
}

// --- QoS: every pairing of ROS 2's profiles with spir's endpoints ---------

struct RosQos {
  const char* name;
  bool reliable;
  bool transient_local;
};

dds_qos_t* rosQos(const RosQos& p) {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, p.reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT,
                       DDS_MSECS(100));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, p.reliable ? 10 : 5);
  dds_qset_durability(q,
                      p.transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  return q;
}

// Waits up to `seconds` for `reader` to take a sample, writing one every 50 ms.
bool delivered(dds_entity_t writer, dds_entity_t reader, double seconds) {
  const nav_msgs_msg_dds__Odometry_ m = encodeOdometry(RobotState{}, 1.0, Kinematics{});
  for (int i = 0; i < static_cast<int>(seconds / 0.05); ++i) {
    if (writer) dds_write(writer, &m);
    void* samples[4] = {};
    dds_sample_info_t infos[4];
    const dds_return_t n = dds_take(reader, samples, infos, 4, 4);
    if (n > 0) dds_return_loan(reader, samples, n);
    for (dds_return_t k = 0; k < n; ++k) {
      if (infos[k].valid_data) return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

class LiveQos : public LiveLink {};

TEST_F(LiveQos, EveryPairingThatMattersMatches) {
  const std::uint32_t d = static_cast<std::uint32_t>(std::stoul(domain()));
  Participant ros(d);
  Participant spir(d);
  const RosQos kDefault{"default (reliable)", true, false};
  const RosQos kSensor{"sensor data (best effort)", false, false};
  int topic = 0;
  const auto rosTopic = [&](const std::string& name) {
    return checked(
        dds_create_topic(ros.id(), &withoutTypeInformation(nav_msgs_msg_dds__Odometry__desc),
                         name.c_str(), nullptr, nullptr),
        name);
  };
  // A ROS 2 publisher of each kind into the station's readers.
  for (const RosQos& p : {kDefault, kSensor}) {
    for (StreamQos stream : {StreamQos::kStates, StreamQos::kImages, StreamQos::kCameraInfo}) {
      const std::string name = "rt/qos_" + std::to_string(topic++);
      dds_qos_t* q = rosQos(p);
      const Entity w(dds_create_writer(ros.id(), rosTopic(name), q, nullptr));
      dds_delete_qos(q);
      RawReader r(spir, nav_msgs_msg_dds__Odometry__desc, name, stream);
      EXPECT_TRUE(delivered(w.id(), r.id(), 5.0)) << p.name << " writer, stream " << name;
    }
  }
  // spir's writers into ROS 2 subscribers of each kind (a default subscriber
  // to spir_robot's odometry, an rqt image view with sensor data QoS).
  for (const RosQos& p : {kDefault, kSensor}) {
    for (StreamQos stream : {StreamQos::kStates, StreamQos::kImages, StreamQos::kCommands}) {
      const std::string name = "rt/qos_" + std::to_string(topic++);
      RawWriter w(spir, nav_msgs_msg_dds__Odometry__desc, name, stream);
      dds_qos_t* q = rosQos(p);
      const Entity r(dds_create_reader(ros.id(), rosTopic(name), q, nullptr));
      dds_delete_qos(q);
      const nav_msgs_msg_dds__Odometry_ m = encodeOdometry(RobotState{}, 1.0, Kinematics{});
      bool got = false;
      for (int i = 0; i < 100 && !got; ++i) {
        w.write(&m);
        got = delivered(0, r.id(), 0.05);
      }
      EXPECT_TRUE(got) << "spir writer, " << p.name << " reader, stream " << name;
    }
  }
  // Latched: /tf_static and /robot_description written before the station
  // joins reach it (tf2's static broadcaster, robot_state_publisher).
  {
    const std::string name = "rt/qos_latched";
    const RosQos latched{"transient local", true, true};
    dds_qos_t* q = rosQos(latched);
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
    const Entity w(dds_create_writer(ros.id(), rosTopic(name), q, nullptr));
    dds_delete_qos(q);
    const nav_msgs_msg_dds__Odometry_ m = encodeOdometry(RobotState{}, 1.0, Kinematics{});
    dds_write(w.id(), &m);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    RawReader late(spir, nav_msgs_msg_dds__Odometry__desc, name, StreamQos::kLatched);
    EXPECT_TRUE(delivered(0, late.id(), 5.0)) << "a late joiner gets the latched sample";
  }
  // The control: a best-effort writer never serves a reliable reader, so the
  // pairings above are not matches by default.
  {
    const std::string name = "rt/qos_control";
    dds_qos_t* q = rosQos(kSensor);
    const Entity w(dds_create_writer(ros.id(), rosTopic(name), q, nullptr));
    dds_delete_qos(q);
    RawReader r(spir, nav_msgs_msg_dds__Odometry__desc, name, StreamQos::kCommands);
    EXPECT_FALSE(delivered(w.id(), r.id(), 1.5));
  }
}

// spir_station --record beside a robot that runs no spir code (the stock
// emulator): the recording holds what arrived, byte for byte, at its receive
// time; Foxglove's own reader (tests/npm) reads it with every CRC and decodes
// every message; and spir reads it back as a ROS 2 recording.
class StationRecording : public LiveLink {};

TEST_F(StationRecording, WhatArrivedOpensInFoxglovesReaderAndReadsBackAsASession) {
  fs::create_directories(dir_ / "robot");
  const fs::path file = dir_ / "session.mcap";
  Process s(stockStation(dir_ / "station", 10.0, {"--record", file.string()}));
  Process r(stockRobot(dir_ / "robot", 10.0, {"--image-interval", "0.5"}));
  ASSERT_TRUE(s.started() && r.started());
  EXPECT_EQ(r.wait(30.0), 0);
  EXPECT_EQ(s.wait(30.0), 0);
  const nlohmann::json st = readJson(dir_ / "station" / "summary.json");
  ASSERT_TRUE(st.is_object());
  const nlohmann::json& counts = st["recording"]["messages"];
  const int states = st["states"]["received"].get<int>();
  const int images = st["images"]["received"].get<int>();
  ASSERT_GT(states, 100);
  ASSERT_GT(images, 5);
  EXPECT_EQ(counts["/odom"].get<int>(), states);
  EXPECT_EQ(counts["/camera/image_raw/compressed"].get<int>(), images);
  EXPECT_GE(counts["/tf_static"].get<int>(), 1);
  EXPECT_GE(counts["/robot_description"].get<int>(), 1);
  EXPECT_GT(counts["/spir/frame"].get<int>(), 50);

  const fs::path npm = SPIR_NPM_DIR;
  ASSERT_TRUE(fs::is_directory(npm / "node_modules" / "@mcap" / "core"))
      << "the npm packages are not installed: run scripts/install-npm";
  const fs::path decoded = dir_ / "decoded.jsonl";
  const std::string command =
      "node " + (npm / "read_mcap.mjs").string() + " " + file.string() + " " + decoded.string();
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  std::ifstream in(decoded);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  const nlohmann::json description = nlohmann::json::parse(line);
  EXPECT_EQ(description["streamed_messages"], description["message_count"]);
  std::map<std::string, int> seen;
  std::uint64_t last_odom_time = 0;
  while (std::getline(in, line)) {
    const nlohmann::json j = nlohmann::json::parse(line);
    const std::string topic = j["topic"];
    ++seen[topic];
    if (topic == "/odom") {
      EXPECT_EQ(j["message"]["child_frame_id"], "base_link");
      const std::uint64_t t = std::stoull(j["log_time"].get<std::string>());
      EXPECT_GE(t, last_odom_time);  // receive times, in order
      last_odom_time = t;
    }
    if (topic == "/camera/image_raw/compressed") {
      EXPECT_EQ(j["message"]["format"], "rgb8; jpeg compressed bgr8");
      EXPECT_GT(j["message"]["data"]["bytes"].get<int>(), 1000);
    }
  }
  EXPECT_EQ(seen["/odom"], states);
  EXPECT_EQ(seen["/camera/image_raw/compressed"], images);
  // Log times are the station's wall clock: within the run.
  const double start_wall = st["start_wall_s"].get<double>();
  EXPECT_NEAR(static_cast<double>(last_odom_time) * 1e-9, start_wall + 10.0, 3.0);

  // spir reads its own recording back as a ROS 2 recording.
  const Log log = readMcapLog(file);
  EXPECT_GT(log.poses.size(), static_cast<std::size_t>(states) * 9 / 10);
  EXPECT_GT(log.images.size(), 3u);
  EXPECT_NEAR(log.robot.robot_T_camera.translation().z(), 1.2, 1e-9);
  EXPECT_EQ(log.camera.width(), 640);
}

// --- The secured link: DDS Security with Cyclone's plugins ------------------

// Keys made here by scripts/live-keys (openssl): this test's authority with
// its robot and station, and the identities each test adds.
class SecureLink : public LiveLink {
 protected:
  void SetUp() override {
    LiveLink::SetUp();
    keys_ = dir_ / "keys";
    liveKeys({keys_.string()});
  }
  static void liveKeys(std::vector<std::string> args) {
    std::string command = SPIR_LIVE_KEYS;
    for (const std::string& a : args) command += " " + a;
    command += " >/dev/null";
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
  }
  std::vector<std::string> secured(std::vector<std::string> argv, const std::string& who) const {
    argv.insert(argv.end(), {"--security", (keys_ / who).string()});
    return argv;
  }
  fs::path keys_;
};

TEST_F(SecureLink, TheDriveWorksSecuredAndTheWatchdogStopsTheRobotAfterTheStation) {
  Process s(secured(station(dir_ / "station", 16.0), "station"));
  Process r(secured(robot(dir_ / "robot", 22.0), "robot"));
  ASSERT_TRUE(s.started() && r.started());
  EXPECT_EQ(s.wait(40.0), 0);
  EXPECT_EQ(r.wait(30.0), 0);
  const nlohmann::json st = readJson(dir_ / "station" / "summary.json");
  const nlohmann::json ro = readJson(dir_ / "robot" / "summary.json");
  ASSERT_TRUE(st.is_object() && ro.is_object());
  EXPECT_EQ(st["security"], "dds-security");
  EXPECT_EQ(ro["security"], "dds-security");
  EXPECT_NEAR(st["states"]["rate_hz"].get<double>(), 50.0, 3.0);
  EXPECT_NEAR(st["states"]["age_at_arrival_s"]["p50"].get<double>(), 0.5, 0.05);
  EXPECT_GT(st["images"]["stored"].get<int>(), 4);
  EXPECT_GT(st["frames_with_background"].get<double>(), 0.5 * st["frames"].get<double>());
  // The station drove; the robot took its commands, and stopped by its own
  // watchdog once the station had gone (at 16 s of the robot's 22).
  EXPECT_GT(ro["commands"]["applied"].get<int>(), 50) << ro["commands"].dump();
  EXPECT_EQ(ro["commands"]["refused"].get<int>(), 0);
  EXPECT_GE(ro["commands"]["watchdog_stops"].get<int>(), 1);
}

// One would-be participant (tests/live/intruder.cpp) as its own process,
// with `security` (empty: plain DDS), listening and, with `drive`, driving.
std::vector<std::string> intruder(const fs::path& out, const fs::path& security, bool drive) {
  std::vector<std::string> argv{
      SPIR_LIVE_INTRUDER, "--domain", domain(), "--seconds", "12", "--out", out.string()};
  if (!security.empty()) argv.insert(argv.end(), {"--security", security.string()});
  if (drive) argv.push_back("--drive");
  return argv;
}

// Against a secured robot: a participant without a certificate, one whose
// certificate another authority signed, a station revoked since (it kept
// its folder from before, without the new CRL), one whose certificate has
// expired, and an observer, whose permissions let it read but not publish
// commands. Only the observer hears the robot; no command reaches it.
TEST_F(SecureLink, OnlyTheAuthoritysPermittedIdentitiesHearTheRobotAndNoneOfTheseDrivesIt) {
  const fs::path other = dir_ / "other_keys";
  liveKeys({other.string()});
  liveKeys({keys_.string(), "--add", "eye", "--role", "observer"});
  liveKeys({keys_.string(), "--add", "late", "--role", "station", "--expired"});
  liveKeys({keys_.string(), "--add", "gone", "--role", "station"});
  fs::copy(keys_ / "gone", dir_ / "gone_kept");
  liveKeys({keys_.string(), "--revoke", "gone"});  // before the robot reads its CRL
  Process r(secured(robot(dir_ / "robot", 18.0), "robot"));
  ASSERT_TRUE(r.started());
  Process plain(intruder(dir_ / "plain.json", {}, true));
  Process foreign(intruder(dir_ / "foreign.json", other / "station", true));
  Process revoked(intruder(dir_ / "revoked.json", dir_ / "gone_kept", true));
  Process observer(intruder(dir_ / "observer.json", keys_ / "eye", false));
  Process observer_driving(intruder(dir_ / "observer_driving.json", keys_ / "eye", true));
  Process expired(intruder(dir_ / "expired.json", keys_ / "late", true));
  // An expired certificate, and a cmd_vel writer the observer's permissions
  // do not grant, are refused at once (Cyclone checks both locally too).
  EXPECT_EQ(expired.wait(20.0), 3);
  EXPECT_EQ(observer_driving.wait(20.0), 4);
  for (Process* p : {&plain, &foreign, &revoked, &observer}) EXPECT_EQ(p->wait(30.0), 0);
  EXPECT_EQ(r.wait(30.0), 0);
  const nlohmann::json ro = readJson(dir_ / "robot" / "summary.json");
  ASSERT_TRUE(ro.is_object());
  EXPECT_EQ(readJson(dir_ / "expired.json")["participant"], "refused");
  EXPECT_EQ(readJson(dir_ / "observer_driving.json")["writer"], "refused");
  // The observer shows the robot was there to be heard: 12 s of odometry at
  // 50 Hz (less discovery, the handshake and the link's 0.5 s), and images.
  const nlohmann::json seen = readJson(dir_ / "observer.json");
  EXPECT_GT(seen["states"].get<int>(), 200) << seen.dump();
  EXPECT_GE(seen["images"].get<int>(), 2) << seen.dump();
  for (const char* name : {"plain.json", "foreign.json", "revoked.json"}) {
    const nlohmann::json heard = readJson(dir_ / name);
    EXPECT_EQ(heard["participant"], "created") << name;
    EXPECT_GT(heard["commands_written"].get<int>(), 100) << name;
    EXPECT_EQ(heard["matched_readers"].get<int>(), 0) << name << " " << heard.dump();
    EXPECT_EQ(heard["states"].get<int>(), 0) << name;
    EXPECT_EQ(heard["images"].get<int>(), 0) << name;
  }
  EXPECT_EQ(ro["commands"]["received"].get<int>(), 0) << ro["commands"].dump();
  EXPECT_EQ(ro["commands"]["applied"].get<int>(), 0);
}

// The robot's own limits hold whoever sends the command: a secured station
// identity asking for 100 m/s and full lock, then NaN.
TEST_F(SecureLink, TheRobotClampsCommandsBeyondItsLimitsAndRefusesNonFiniteOnes) {
  Process r(secured(robot(dir_ / "robot", 12.0), "robot"));
  ASSERT_TRUE(r.started());
  {
    Participant p(static_cast<std::uint32_t>(std::stoul(domain())), keys_ / "station");
    Writer<geometry_msgs_msg_dds__Twist_> commands(p, geometry_msgs_msg_dds__Twist__desc,
                                                   topicsFor().commands, StreamQos::kCommands);
    // Discovery and the handshake, then a moment for the robot's reader.
    const Clock::time_point give_up = Clock::now() + std::chrono::seconds(10);
    while (commands.matchedReaders() == 0 && Clock::now() < give_up) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ASSERT_EQ(commands.matchedReaders(), 1);
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    for (int i = 0; i < 40; ++i) {
      geometry_msgs_msg_dds__Twist_ m{};
      m.linear.x = i % 4 == 3 ? std::numeric_limits<double>::quiet_NaN() : 100.0;
      m.angular.z = 50.0;
      commands.write(m);
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }
  EXPECT_EQ(r.wait(30.0), 0);
  const nlohmann::json ro = readJson(dir_ / "robot" / "summary.json");
  ASSERT_TRUE(ro.is_object());
  const nlohmann::json& c = ro["commands"];
  EXPECT_EQ(c["received"].get<int>(), 40) << c.dump();
  EXPECT_EQ(c["refused"].get<int>(), 10);
  EXPECT_EQ(c["clamped"].get<int>(), 30);
  EXPECT_EQ(c["applied"].get<int>(), 30);
  // What it drove: its log's commands, within its limits.
  const Log log = readLog(dir_ / "robot" / "log");
  ASSERT_EQ(log.commands.size(), 30u);
  for (const OperatorCommand& command : log.commands) {
    EXPECT_LE(std::abs(command.speed), c["limits"]["max_speed"].get<double>());
    EXPECT_LE(std::abs(command.steering), c["limits"]["max_steering"].get<double>());
  }
}

}  // namespace
}  // namespace spir::live
