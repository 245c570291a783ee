#pragma once
// One trial of a study: the simulated robot drives one lap of the course
// under an operator's commands, and the operator sees only what the
// condition's display shows.
//
// The loop, on the robot's clock (= the station's; seconds from 0):
//   every state tick (50 Hz)   the plant steps under the commands that have
//                              reached it; the state is offered to the link
//                              and measured (lap.h)
//   every camera frame (10 Hz) the frame is offered to the link; it is
//                              rendered and JPEG-encoded only when the link
//                              will deliver it
//   every command tick (25 Hz) the operator's current inputs are sent: into
//                              the engine and over the uplink to the plant
//   every display frame        what arrived by then goes into the engine (B,
//                              C, D) or the front screen (A); the view is
//                              drawn and handed to the operator, whose answer
//                              holds until its next frame
// A person's trial runs at the wall clock's pace (RunPace::kRealTime); a
// modelled operator's as fast as the machine goes. The trial ends when the
// lap is done, the time limit passes or the operator quits.
//
// Frames: W z up, R at the rear axle; metres, radians, seconds.

#include "study/lap.h"
#include "study/protocol.h"

#include <spir/engine/engine.h>
#include <spir/engine/prediction.h>

#include <opencv2/core/mat.hpp>

#include <filesystem>
#include <optional>
#include <string>

namespace spir::study {

/// What the operator's screen shows at one display frame.
struct Display {
  double t = 0.0;  ///< s, display time
  Condition condition = Condition::kSpir;
  /// The frame as drawn (BGR, render size); null when the operator does not
  /// want pixels (Operator::wantsPixels).
  const cv::Mat* image = nullptr;
  /// B, C, D: the engine's account of the frame (drawn pose, background camera,
  /// zoom, ages); null for A.
  const FrameInfo* info = nullptr;
  /// A: the shown front image's capture stamp and pose (the image's own,
  /// delayed pose); empty until an image has arrived.
  std::optional<RobotTime> front_stamp;
  Pose3 front_world_T_robot = Pose3::Identity();
  /// B, C, D: metres per pixel at the robot's place on the screen, as on the
  /// protocol's display size (from this frame's view); empty without a
  /// background or with the robot behind the camera.
  std::optional<double> metres_per_pixel;
  bool guide_lines = false;  ///< the view shows guide lines (C, D)
  bool stale = false;        ///< the HUD says STALE
};

/// Who drives: a person at the controls or a modelled operator. act() is
/// called once per display frame, in order, from the trial's thread.
class Operator {
 public:
  virtual ~Operator() = default;
  /// A trial starts (after its instruction screen, for a person).
  virtual void begin(const PlannedTrial& trial, const RobotDescription& robot) = 0;
  /// The inputs wanted from now on: speed (m/s) and steering (rad, the
  /// bicycle-model angle).
  virtual DriveInputs act(const Display& display) = 0;
  /// Whether act() needs display.image (rendering costs time).
  virtual bool wantsPixels() const = 0;
  /// A person stopped the study (the trial is then cut short).
  virtual bool quit() const { return false; }
};

enum class RunPace { kAsFastAsPossible, kRealTime };

struct TrialSettings {
  double time_limit = 900.0;  ///< s
  std::string front_link = "paper-front";
  std::string spir_link = "paper-spir";
  int render_width = 1280;  ///< the frames drawn (for a person: the window)
  int render_height = 720;
  int display_width = 1280;  ///< the display metres_per_pixel refers to
  int display_height = 720;
  double display_rate = 30.0;  ///< Hz
  RunPace pace = RunPace::kAsFastAsPossible;
  std::filesystem::path log;  ///< the session log (and display.csv) to write; empty: none
  /// A PNG of the first display frame at or after `still_at` (s) as the
  /// operator saw it, at the render size; empty: none. For A the received
  /// images are then decoded whatever the operator wants.
  std::filesystem::path still;
  double still_at = 20.0;
  bool log_images = true;
};

struct TrialOutcome {
  LapMeasures lap;
  bool started = true;  ///< false: the operator quit before it began (nothing ran)
  bool quit = false;    ///< the operator stopped it
  int frames = 0;       ///< display frames
  int frames_with_background = 0;
  int images_received = 0;
  double mean_pose_age = 0.0;  ///< s, over the SPIR frames with a background
  double wall_seconds = 0.0;
};

/// The header of display.csv, written beside each trial's log files: one row
/// per display frame -- t (s), shown (a robot or front image on screen),
/// drawn_x/y/yaw (W; the front image's capture pose in A), age (s, display
/// time minus the drawn pose's stamp), metres_per_pixel (empty when not
/// measured), stale, zoom (the factor s), and the operator's answer: speed
/// (m/s) and steering (rad).
extern const char* const kDisplayCsvHeader;

/// Runs one trial. Throws std::invalid_argument for bad settings and
/// std::runtime_error when the log cannot be written.
TrialOutcome runTrial(const PlannedTrial& trial, const TrialSettings& settings, Operator& op);

/// The engine view of a SPIR condition (B, C or D), labelled for the HUD.
ViewSettings viewFor(Condition condition, const std::string& link);

}  // namespace spir::study
