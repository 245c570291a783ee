#include "replay/soak.h"

#include <spir/engine/robot_file.h>
#include <spir/util/percentile.h>

#include "sim/simulator.h"

#include <spir/engine/engine.h>
#include <spir/engine/jpeg.h>

#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <fstream>
#include <queue>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace spir::samples {
namespace {

using Clock = std::chrono::steady_clock;

// A message on its way to the station.
struct InFlight {
  StationTime at;
  bool image = false;
  RobotState state;     // poses
  RobotTime stamp;      // images
  Pose3 world_T_robot;  // images
  std::vector<std::uint8_t> jpeg;
  bool operator>(const InFlight& other) const { return at > other.at; }
};

// The robot: the simulator's lap driven again and again, stamps running on,
// offering its states and camera frames to the link.
class RobotSide {
 public:
  RobotSide(const LinkScenario& link, std::uint64_t seed)
      : sim_(soakSim()), link_(link.link, seed), jump_(link.clock_jump) {}

  const Simulator& sim() const { return sim_; }
  const LinkSettings& link() const { return link_.settings(); }

  // Everything the robot does up to robot time t.
  void advanceTo(double t) {
    const double pose_dt = 1.0 / sim_.settings().pose_rate;
    const int per_image =
        static_cast<int>(std::lround(sim_.settings().pose_rate / sim_.settings().image_rate));
    for (; next_tick_ * pose_dt <= t; ++next_tick_) {
      const double at = static_cast<double>(next_tick_) * pose_dt;
      const RobotState state = stateAt(at);
      offerPose(state);
      if (next_tick_ % per_image == 0) offerImage(state);
    }
  }

  // The true state at robot time t (the lap repeats; the stamp runs on).
  RobotState stateAt(double t) const {
    const double lap = sim_.settings().duration;
    RobotState state = sim_.truthAt(robotTime(std::fmod(t, lap)));
    state.stamp = robotTime(t);
    return state;
  }

  // The driver's command in force at station time t (same lap shift).
  OperatorCommand commandAt(double t) const {
    const double lap = sim_.settings().duration;
    const std::vector<OperatorCommand>& commands = sim_.commands();
    const double tl = std::fmod(t, lap);
    auto it = std::upper_bound(commands.begin(), commands.end(), stationTime(tl),
                               [](StationTime s, const OperatorCommand& c) { return s < c.stamp; });
    OperatorCommand command = it == commands.begin() ? commands.front() : *(it - 1);
    command.stamp = stationTime(t);
    return command;
  }

  bool nextArrival(StationTime by, InFlight& out) {
    if (flight_.empty() || flight_.top().at > by) return false;
    out = flight_.top();
    flight_.pop();
    return true;
  }

 private:
  static SimSettings soakSim() {
    SimSettings settings;
    settings.seed = 3;
    return settings;
  }

  void offerPose(RobotState state) {
    const RobotTime sent = state.stamp;
    if (jump_) state.stamp = jump_->apply(state.stamp);
    for (const Delivery& d : link_.channel(Stream::kPoses).offer(sent, 120)) {
      InFlight m;
      m.at = d.arrival;
      m.state = state;
      flight_.push(std::move(m));
    }
  }

  void offerImage(const RobotState& state) {
    // The frame is rendered and encoded only when the link takes it (the
    // size offered is a typical one: the soak's link has no bit rate).
    const std::vector<Delivery> deliveries =
        link_.channel(Stream::kImages).offer(state.stamp, 30000);
    if (deliveries.empty()) return;
    sim_.renderOnboard(state, frame_);
    const std::vector<std::uint8_t> jpeg = link_.encodeImage(frame_);
    for (const Delivery& d : deliveries) {
      InFlight m;
      m.at = d.arrival;
      m.image = true;
      m.stamp = jump_ ? jump_->apply(state.stamp) : state.stamp;
      m.world_T_robot = state.world_T_robot;
      m.jpeg = jpeg;
      flight_.push(std::move(m));
    }
  }

  Simulator sim_;
  LinkModel link_;
  std::optional<ClockJump> jump_;
  std::int64_t next_tick_ = 0;
  cv::Mat frame_;
  std::priority_queue<InFlight, std::vector<InFlight>, std::greater<>> flight_;
};

// Frame times in 0.05 ms bins up to 250 ms: percentiles in fixed memory.
class FrameTimes {
 public:
  void add(double ms) {
    const auto bin = static_cast<std::size_t>(std::clamp(ms / kBin, 0.0, kBins - 1.0));
    ++bins_[bin];
    ++count_;
    max_ = std::max(max_, ms);
  }
  double percentile(double p) const {
    // spir::percentile's nearest rank, over the bins: the upper edge of the
    // bin that holds the rank-th time.
    if (count_ == 0) return 0.0;
    const std::uint64_t rank = nearestRank(count_, p);
    std::uint64_t seen = 0;
    for (std::size_t i = 0; i < bins_.size(); ++i) {
      seen += bins_[i];
      if (seen >= rank) return (static_cast<double>(i) + 1.0) * kBin;
    }
    return max_;
  }
  double max() const { return max_; }
  void clear() { *this = FrameTimes{}; }

 private:
  static constexpr double kBin = 0.05;
  static constexpr std::size_t kBins = 5000;
  std::array<std::uint64_t, kBins> bins_{};
  std::uint64_t count_ = 0;
  double max_ = 0.0;
};

// The station's hostile messages at robot time t (between t0 and t1).
void pushHostile(Engine& engine, const RobotSide& robot, double t0, double t1, std::uint64_t seed) {
  if (t0 < 0.0) return;  // not before the first frame
  const Pose3 mount = robot.sim().robot().robot_T_camera;
  if (std::floor(t1 / 7.0) > std::floor(t0 / 7.0)) {
    std::vector<std::uint8_t> junk = {0xFF, 0xD8, 0xFF};
    for (int i = 0; i < 300; ++i)
      junk.push_back(static_cast<std::uint8_t>((seed + i) * 2654435761u >> 13));
    engine.pushImage({robotTime(t1), junk, robot.sim().camera(), mount, std::nullopt});
    RobotState nan = robot.stateAt(t1);
    nan.world_T_robot.translation().x() = std::nan("");
    engine.pushState(nan);
  }
  if (std::floor(t1 / 60.0) > std::floor(t0 / 60.0)) {
    RobotState far = robot.stateAt(t1);
    far.stamp = robotTime(1e9);
    engine.pushState(far);
  }
}

// Each bound names its option (spir_soak's), the rule and the value given.
void checkOptions(const SoakOptions& o) {
  const auto refuse = [](const char* option, const std::string& rule, double value) {
    std::ostringstream why;
    why << "soak: " << option << " " << rule << ", got " << value;
    throw std::invalid_argument(why.str());
  };
  if (!(o.duration > 0.0 && o.duration <= 1e7))
    refuse("--duration", "must lie in (0, 1e7] s", o.duration);
  if (!(o.wall_limit >= 0.0 && o.wall_limit <= 1e7))
    refuse("--wall", "must lie in [0, 1e7] s (0: none)", o.wall_limit);
  if (!(o.speedup >= 0.0 && o.speedup <= 1e6))
    refuse("--speedup", "must lie in [0, 1e6] (0: as fast as it goes)", o.speedup);
  if (!(o.fps >= 1.0 && o.fps <= 1000.0)) refuse("--fps", "must lie in [1, 1000]", o.fps);
  if (o.width < 16 || o.width > 4096) refuse("--width", "must lie in [16, 4096]", o.width);
  if (o.height < 16 || o.height > 4096) refuse("--height", "must lie in [16, 4096]", o.height);
  if (o.max_records < 1 || o.max_records > kMaxSoakRecords) {
    refuse("--max-records", "must lie in [1, " + std::to_string(kMaxSoakRecords) + "]",
           static_cast<double>(o.max_records));
  }
  if (!(o.sample_every >= 0.1 && o.duration / o.sample_every <= 1e6)) {
    refuse("--sample-every", "must be at least 0.1 s and give at most 1e6 samples over --duration",
           o.sample_every);
  }
}

}  // namespace

LinkScenario soakLink(double duration) {
  LinkScenario scenario{linkPreset("paper-spir"), std::nullopt};
  LinkSettings& link = scenario.link;
  link.name = "soak";
  for (StreamSettings* s : {&link.images, &link.poses}) {
    s->loss = 0.1;
    s->burst = {0.01, 0.3};
    s->reorder = 0.05;
    s->duplicate = 0.05;
    for (double t = 300.0; t < duration; t += 300.0) {
      s->outages.push_back({robotTime(t), robotTime(t + 10.0)});
    }
  }
  return scenario;
}

double residentMiB() {
  std::ifstream statm("/proc/self/statm");
  double pages_total = 0.0, pages_resident = 0.0;
  statm >> pages_total >> pages_resident;
  return pages_resident * static_cast<double>(::sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

namespace {

// The engine a soak drives: the simulated robot, a small store, the closed
// loop's prediction and the ghost on.
EngineSettings soakEngineSettings(const SoakOptions& o, const LinkScenario& link,
                                  const RobotDescription& robot) {
  EngineSettings settings;
  settings.robot = robot;
  settings.store.max_records = o.max_records;
  settings.clock = link.link.clock;
  settings.uplink_delay = link.link.command_delay;
  settings.view.prediction.mode = PredictionMode::kCommands;
  settings.view.ghost.enabled = true;
  settings.view.link_label = link.link.name;
  return settings;
}

// What has arrived by station time t goes into the engine.
void pushArrivals(RobotSide& robot, double t, const EngineSettings& settings, Engine& engine) {
  InFlight m;
  while (robot.nextArrival(stationTime(t), m)) {
    if (m.image) {
      engine.pushImage({m.stamp, std::move(m.jpeg), robot.sim().camera(),
                        settings.robot.robot_T_camera, m.world_T_robot});
    } else {
      engine.pushState(m.state);
    }
  }
}

SoakSample sampleNow(double t, double wall_s, const SoakReport& report, const FrameTimes& window,
                     const Engine& engine) {
  SoakSample s;
  s.robot_s = t;
  s.wall_s = wall_s;
  s.rss_mib = residentMiB();
  s.frames = report.frames;
  s.window_p99_ms = window.percentile(0.99);
  s.records = engine.records().size();
  s.record_bytes = engine.records().bytes();
  s.cache_bytes = engine.records().cache().bytes();
  s.poses = engine.poses().size();
  s.rejected =
      engine.records().rejected() + engine.poses().rejected() + engine.commands().rejected();
  return s;
}

// The engine's totals, and whether memory stayed flat once warm: the store
// full (its count bound) and a quarter of the run behind.
void finishReport(const SoakOptions& o, const FrameTimes& all, const Engine& engine,
                  SoakReport& report) {
  report.p50_ms = all.percentile(0.50);
  report.p99_ms = all.percentile(0.99);
  report.max_ms = all.max();
  report.images_rejected = engine.records().rejected();
  report.states_rejected = engine.poses().rejected();
  report.commands_rejected = engine.commands().rejected();
  report.clock_jumps = engine.poses().switches();
  const std::vector<SoakSample>& samples = report.samples;
  std::size_t warm = samples.size();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (samples[i].records >= o.max_records && i * 4 >= samples.size()) {
      warm = i;
      break;
    }
  }
  if (warm < samples.size()) {
    report.warm_sample = warm;
    report.rss_warm_mib = samples[warm].rss_mib;
    report.rss_end_mib = samples.back().rss_mib;
    report.flat =
        report.rss_end_mib - report.rss_warm_mib <= std::max(8.0, 0.03 * report.rss_warm_mib);
  }
}

}  // namespace

SoakReport runSoak(const SoakOptions& o, const std::function<void(const SoakSample&)>& on_sample) {
  checkOptions(o);
  const LinkScenario link = o.link ? *o.link : soakLink(o.duration);
  RobotSide robot(link, o.seed);
  const EngineSettings settings = soakEngineSettings(o, link, robot.sim().robot());
  Engine engine(settings, robotModelFor(settings.robot));

  SoakReport report;
  FrameTimes all, window;
  cv::Mat out(o.height, o.width, CV_8UC3);
  const auto started = Clock::now();
  const auto wall = [&] { return std::chrono::duration<double>(Clock::now() - started).count(); };
  const double dt = 1.0 / o.fps;
  double next_sample = o.sample_every;
  double last_command = -1.0;
  const double command_dt = 1.0 / robot.sim().settings().command_rate;
  for (double t = 0.0; t <= o.duration; t += dt) {
    if (o.wall_limit > 0.0 && wall() >= o.wall_limit) break;
    if (o.speedup > 0.0 && t / o.speedup > wall()) {
      std::this_thread::sleep_for(std::chrono::duration<double>(t / o.speedup - wall()));
    }
    robot.advanceTo(link.link.clock.toRobot(stationTime(t)).time_since_epoch().count());
    pushArrivals(robot, t, settings, engine);
    for (; last_command + command_dt <= t; last_command += command_dt) {
      engine.pushCommand(robot.commandAt(last_command + command_dt));
    }
    pushHostile(engine, robot, t - dt, t, report.frames);
    const FrameInfo info = engine.renderFrame(stationTime(t), out);
    all.add(info.render_ms);
    window.add(info.render_ms);
    ++report.frames;
    report.robot_s = t;
    if (t >= next_sample) {
      next_sample += o.sample_every;
      report.samples.push_back(sampleNow(t, wall(), report, window, engine));
      window.clear();
      if (on_sample) on_sample(report.samples.back());
    }
  }
  report.wall_s = wall();
  finishReport(o, all, engine, report);
  return report;
}

}  // namespace spir::samples
