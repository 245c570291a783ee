#include "spir/engine/zoom.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace spir {

const char* toString(ZoomMode mode) {
  switch (mode) {
    case ZoomMode::kOff:
      return "off";
    case ZoomMode::kPaper:
      return "paper";
    case ZoomMode::kRobotCentred:
      return "robot-centred";
  }
  return "unknown";
}

double zoomFieldOfView(double robot_height, double d, double k) {
  return 2.0 * std::atan(robot_height / (2.0 * d * k));
}

double zoomFactor(double theta0, double theta) {
  return std::tan(0.5 * theta0) / std::tan(0.5 * theta);
}

void validate(const ZoomSettings& settings) {
  if (!(settings.k > 0.0 && settings.k < 1.0)) {
    throw std::invalid_argument("ZoomSettings: k must be in (0, 1)");
  }
  if (!(settings.s_max >= 1.0) || !std::isfinite(settings.s_max)) {
    throw std::invalid_argument("ZoomSettings: s_max must be a finite number >= 1");
  }
  if (!(settings.s_min > 0.0 && settings.s_min <= 1.0)) {
    throw std::invalid_argument("ZoomSettings: s_min must be in (0, 1]");
  }
}

namespace {

// Where a crop of `size` pixels may be centred along an image axis of `n`
// pixels (pixel centres 0 .. n - 1): inside the image when it fits, around
// it when it does not.
double keepToImage(double centre, double size, double n) {
  const double a = -0.5 + 0.5 * size;
  const double b = n - 0.5 - 0.5 * size;
  return std::clamp(centre, std::min(a, b), std::max(a, b));
}

bool runsPast(const PixelRect& crop, double W, double H) {
  constexpr double kSlack = 0.01;  // px
  return crop.x < -0.5 - kSlack || crop.y < -0.5 - kSlack ||
         crop.x + crop.width > W - 0.5 + kSlack || crop.y + crop.height > H - 0.5 + kSlack;
}

// The rows the robot spans in the background image: its outline's when
// every point of it is in front of the camera, else its body box's when all
// of that is; empty otherwise.
std::optional<double> apparentRows(const CameraModel& camera, const Pose3& camera_T_robot,
                                   const Eigen::AlignedBox3d& body,
                                   std::span<const Eigen::Vector3d> outline_R) {
  if (!outline_R.empty()) {
    double lo = std::numeric_limits<double>::infinity();
    double hi = -lo;
    bool all = true;
    for (const Eigen::Vector3d& p : outline_R) {
      const std::optional<Eigen::Vector2d> pixel = camera.project(camera_T_robot * p);
      if (!pixel) {
        all = false;
        break;
      }
      lo = std::min(lo, pixel->y());
      hi = std::max(hi, pixel->y());
    }
    if (all) return hi - lo;
  }
  const BoxProjection box = camera.projectBox(body, camera_T_robot);
  if (!box.allInFront()) return std::nullopt;
  return box.pixels.max().y() - box.pixels.min().y();
}

}  // namespace

Zoom computeZoom(const CameraModel& background, const Pose3& camera_T_robot,
                 const Eigen::AlignedBox3d& body, double robot_height, const ZoomSettings& settings,
                 int out_width, int out_height, std::span<const Eigen::Vector3d> outline_R) {
  validate(settings);
  if (out_width < 1 || out_height < 1 || !(robot_height > 0.0)) {
    throw std::invalid_argument("computeZoom: need an output size >= 1 and robot_height > 0");
  }
  // The unzoomed view: the largest centred crop with the output's aspect.
  const double W = background.width();
  const double H = background.height();
  const double aspect = static_cast<double>(out_width) / out_height;
  const double base_h = std::min(H, W / aspect);
  const double base_w = base_h * aspect;

  Zoom zoom{0.0, 0.0, 0.0, 0.0, 1.0, false, {}, background};
  zoom.theta0 = 2.0 * std::atan(base_h / (2.0 * background.fy()));
  const Eigen::Vector3d centre_C = camera_T_robot * body.center();
  zoom.depth = centre_C.z() > 0.0 ? centre_C.z() : 0.0;
  zoom.d = zoom.depth;
  if (settings.distance == ZoomDistance::kApparent && zoom.depth > 0.0) {
    const std::optional<double> rows = apparentRows(background, camera_T_robot, body, outline_R);
    // The depth at which an upright robot_height-tall object spans as many rows.
    if (rows && *rows > 0.0) zoom.d = robot_height * background.fy() / *rows;
  }

  double s = 1.0;
  if (settings.mode != ZoomMode::kOff) {
    if (zoom.d > 0.0) {
      zoom.theta = zoomFieldOfView(robot_height, zoom.d, settings.k);
      s = zoomFactor(zoom.theta0, zoom.theta);
      if (s < settings.s_min || s > settings.s_max) {
        zoom.clamped = true;
        s = std::clamp(s, settings.s_min, settings.s_max);
      }
    } else {
      zoom.clamped = true;
    }
  }
  zoom.s = s;
  zoom.theta = 2.0 * std::atan(std::tan(0.5 * zoom.theta0) / s);

  const double crop_w = base_w / s;
  const double crop_h = base_h / s;
  // Centre of the crop in pixel coordinates; the image centre is (W-1)/2, (H-1)/2.
  Eigen::Vector2d centre(0.5 * (W - 1.0), 0.5 * (H - 1.0));
  if (settings.mode == ZoomMode::kRobotCentred && zoom.d > 0.0) {
    if (const auto pixel = background.project(centre_C)) centre = *pixel;
    if (settings.clamp_to_image) {
      centre.x() = keepToImage(centre.x(), crop_w, W);
      centre.y() = keepToImage(centre.y(), crop_h, H);
    }
  }
  zoom.crop = {centre.x() - 0.5 * crop_w, centre.y() - 0.5 * crop_h, crop_w, crop_h};
  zoom.padded = runsPast(zoom.crop, W, H);
  zoom.output = background.cropped(zoom.crop, out_width, out_height);
  return zoom;
}

void HeightSteadiness::add(double height_px, std::uint64_t background) {
  if (!(height_px > 0.0) || !std::isfinite(height_px)) return;
  if (n_ > 0 && background != previous_background_) {
    jump_sum_ += std::abs(height_px - previous_) / previous_;
    ++jumps_;
  }
  previous_ = height_px;
  previous_background_ = background;
  heights_.push_back(height_px);
  ++n_;
  sum_ += height_px;
  sq_ += height_px * height_px;
}

double HeightSteadiness::cv() const {
  if (n_ < 2) return 0.0;
  const double n = static_cast<double>(n_);
  const double mean = sum_ / n;
  return std::sqrt(std::max(0.0, sq_ / n - mean * mean)) / mean;
}

}  // namespace spir

namespace spir {

double HeightSteadiness::medianPx() const {
  if (heights_.empty()) return 0.0;
  std::vector<double> sorted = heights_;
  const std::size_t half = sorted.size() / 2;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(half),
                   sorted.end());
  const double upper = sorted[half];
  if (sorted.size() % 2 == 1) return upper;
  const double lower =
      *std::max_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(half));
  return 0.5 * (lower + upper);
}

double HeightSteadiness::maxOverMedian() const {
  if (heights_.empty()) return 0.0;
  return *std::max_element(heights_.begin(), heights_.end()) / medianPx();
}

double HeightSteadiness::minOverMedian() const {
  if (heights_.empty()) return 0.0;
  return *std::min_element(heights_.begin(), heights_.end()) / medianPx();
}

}  // namespace spir
