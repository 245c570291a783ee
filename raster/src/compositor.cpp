#include "spir/raster/compositor.h"

#include "resample.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <stdexcept>

namespace spir {

namespace {

inline cv::Vec3b over(const cv::Vec3b& top, float alpha, const cv::Vec3b& under) {
  const float keep = 1.0f - alpha;
  return cv::Vec3b(static_cast<uchar>(top[0] * alpha + under[0] * keep + 0.5f),
                   static_cast<uchar>(top[1] * alpha + under[1] * keep + 0.5f),
                   static_cast<uchar>(top[2] * alpha + under[2] * keep + 0.5f));
}

}  // namespace

const char* toString(Padding padding) {
  switch (padding) {
    case Padding::kColour:
      return "colour";
    case Padding::kEdge:
      return "edge";
  }
  return "unknown";
}

void paintHud(const HudText& hud, cv::Mat& image) {
  const double scale = std::max(0.4, image.rows / 900.0);
  const int thickness = std::max(1, static_cast<int>(scale * 1.5));
  const int line = static_cast<int>(26 * scale);
  const int top_lines = (hud.status.empty() ? 0 : 1) + (hud.label.empty() ? 0 : 1);
  if (top_lines > 0) {
    // Clipped to the image: a 16-row output is smaller than the text band.
    const cv::Rect box(0, 0, image.cols, std::min(image.rows, line * top_lines + line / 3));
    cv::Mat band = image(box);
    band *= 0.45;  // darken behind the text
  }
  int y = line;
  for (const std::string* text : {&hud.status, &hud.label}) {
    if (text->empty()) continue;
    cv::putText(image, *text, {line / 3, y}, cv::FONT_HERSHEY_SIMPLEX, 0.6 * scale,
                text == &hud.status ? cv::Scalar(255, 255, 255) : cv::Scalar(220, 220, 220),
                thickness, cv::LINE_AA);
    y += line;
  }
  y = image.rows - line / 2;
  if (!hud.alarm.empty()) {
    cv::putText(image, hud.alarm, {line / 3, y}, cv::FONT_HERSHEY_SIMPLEX, 1.6 * scale,
                cv::Scalar(0, 0, 255), thickness * 3, cv::LINE_AA);
    y -= 2 * line;
  }
  if (!hud.warning.empty()) {
    cv::putText(image, hud.warning, {line / 3, y}, cv::FONT_HERSHEY_SIMPLEX, 0.8 * scale,
                cv::Scalar(0, 200, 255), thickness, cv::LINE_AA);
    y -= line;
  }
  if (!hud.notice.empty()) {
    cv::putText(image, hud.notice, {line / 3, y}, cv::FONT_HERSHEY_SIMPLEX, 0.7 * scale,
                cv::Scalar(0, 200, 255), thickness, cv::LINE_AA);
  }
}

void paintWaitingScreen(std::string_view message, cv::Mat& image) {
  image.setTo(cv::Scalar::all(40));
  cv::putText(image, std::string(message), {image.cols / 20, image.rows / 2},
              cv::FONT_HERSHEY_SIMPLEX, std::max(0.5, image.rows / 700.0),
              cv::Scalar(220, 220, 220), 2, cv::LINE_AA);
}

void Compositor::compose(const cv::Mat& background, const PixelRect& crop, const RobotLayer* robot,
                         const LineLayer* lines, const HudText* hud, cv::Mat& out) {
  if (out.empty()) throw std::invalid_argument("Compositor: give the output size (a sized buffer)");
  if (out.type() != CV_8UC3 && out.type() != CV_8UC4) {
    throw std::invalid_argument("Compositor: the output must be CV_8UC3 or CV_8UC4");
  }
  cv::Mat& target = out.type() == CV_8UC3 ? out : bgr_;
  target.create(out.size(), CV_8UC3);
  resample(background, crop, target);
  overlay(robot, lines, hud, target);
  if (out.type() == CV_8UC4) cv::cvtColor(target, out, cv::COLOR_BGR2BGRA);
}

void Compositor::resample(const cv::Mat& background, const PixelRect& crop, cv::Mat& out) const {
  if (background.empty() || background.type() != CV_8UC3) {
    throw std::invalid_argument("Compositor: the background must be a CV_8UC3 image");
  }
  if (out.empty() || out.type() != CV_8UC3) {
    throw std::invalid_argument("Compositor: resample needs a sized CV_8UC3 output");
  }
  detail::resampleBilinear(background, crop, settings_.border, out,
                           settings_.padding == Padding::kEdge);
}

namespace {

// The columns [begin, end) that row y can hold a layer pixel in: the robot's
// bounds and the lines' span on that row (or their bounds), within `region`.
struct Columns {
  int begin;
  int end;
};

Columns layerColumns(int y, const cv::Rect& region, const cv::Rect& robot_bounds,
                     const LineLayer* lines, bool line_spans) {
  Columns c{region.x + region.width, region.x};
  if (y >= robot_bounds.y && y < robot_bounds.y + robot_bounds.height) {
    c = {robot_bounds.x, robot_bounds.x + robot_bounds.width};
  }
  if (line_spans) {
    c.begin = std::min(c.begin, lines->span_begin[static_cast<std::size_t>(y)]);
    c.end = std::max(c.end, lines->span_end[static_cast<std::size_t>(y)]);
  } else if (lines && y >= lines->bounds.y && y < lines->bounds.y + lines->bounds.height) {
    c.begin = std::min(c.begin, lines->bounds.x);
    c.end = std::max(c.end, lines->bounds.x + lines->bounds.width);
  }
  return {std::max(c.begin, region.x), std::min(c.end, region.x + region.width)};
}

// One row's layers, in depth order, over the row's pixels.
void overlayRow(int y, Columns columns, const RobotLayer* robot, const LineLayer* lines,
                cv::Mat& out) {
  cv::Vec3b* pixel = out.ptr<cv::Vec3b>(y);
  const float* ra = robot ? robot->alpha.ptr<float>(y) : nullptr;
  const float* rd = robot ? robot->depth.ptr<float>(y) : nullptr;
  const cv::Vec3b* rc = robot ? robot->colour.ptr<cv::Vec3b>(y) : nullptr;
  const float* la = lines ? lines->alpha.ptr<float>(y) : nullptr;
  const float* ld = lines ? lines->depth.ptr<float>(y) : nullptr;
  const cv::Vec3b* lc = lines ? lines->colour.ptr<cv::Vec3b>(y) : nullptr;
  for (int x = columns.begin; x < columns.end; ++x) {
    const float robot_alpha = ra ? ra[x] : 0.0f;
    const float line_alpha = la ? la[x] : 0.0f;
    if (line_alpha <= 0.0f) {
      // The common cases: nothing here, or only the robot; an opaque robot
      // pixel is its colour (what over() gives at alpha 1).
      if (robot_alpha >= 1.0f) {
        pixel[x] = rc[x];
      } else if (robot_alpha > 0.0f) {
        pixel[x] = over(rc[x], robot_alpha, pixel[x]);
      }
      continue;
    }
    cv::Vec3b c = pixel[x];
    if (robot_alpha > 0.0f && ld[x] < rd[x]) {
      c = over(lc[x], line_alpha, over(rc[x], robot_alpha, c));  // line in front
    } else {
      c = over(lc[x], line_alpha, c);
      if (robot_alpha > 0.0f) c = over(rc[x], robot_alpha, c);
    }
    pixel[x] = c;
  }
}

}  // namespace

void Compositor::overlay(const RobotLayer* robot, const LineLayer* lines, const HudText* hud,
                         cv::Mat& out) const {
  if (out.empty() || out.type() != CV_8UC3) {
    throw std::invalid_argument("Compositor: overlay needs a CV_8UC3 image");
  }
  const cv::Size size = out.size();
  if ((robot && robot->alpha.size() != size) || (lines && lines->alpha.size() != size)) {
    throw std::invalid_argument("Compositor: the layers must have the output's size");
  }
  cv::Rect region;
  if (robot) region |= robot->bounds;
  if (lines) region |= lines->bounds;
  region &= cv::Rect(0, 0, size.width, size.height);
  const bool line_spans = lines &&
                          lines->span_begin.size() == static_cast<std::size_t>(size.height) &&
                          lines->span_end.size() == static_cast<std::size_t>(size.height);
  const cv::Rect robot_bounds = robot ? robot->bounds : cv::Rect();
  for (int y = region.y; y < region.y + region.height; ++y) {
    overlayRow(y, layerColumns(y, region, robot_bounds, lines, line_spans), robot, lines, out);
  }
  if (hud) paintHud(*hud, out);
}

namespace {

// A ghost pixel on its silhouette: covered, with an uncovered 4-neighbour.
bool onSilhouette(const cv::Mat& alpha, int x, int y) {
  if (alpha.at<float>(y, x) <= 0.5f) return false;
  const int dx[4] = {-1, 1, 0, 0};
  const int dy[4] = {0, 0, -1, 1};
  for (int i = 0; i < 4; ++i) {
    const int nx = x + dx[i];
    const int ny = y + dy[i];
    if (nx < 0 || ny < 0 || nx >= alpha.cols || ny >= alpha.rows) return true;
    if (alpha.at<float>(ny, nx) <= 0.5f) return true;
  }
  return false;
}

}  // namespace

void mergeGhost(const RobotLayer& ghost, int downscale, const GhostLook& look, RobotLayer& robot) {
  if (downscale < 1 || ghost.alpha.empty() || robot.alpha.empty()) {
    throw std::invalid_argument("mergeGhost: empty layers or a downscale below 1");
  }
  if (ghost.alpha.cols * downscale < robot.alpha.cols - downscale + 1 ||
      ghost.alpha.rows * downscale < robot.alpha.rows - downscale + 1) {
    throw std::invalid_argument("mergeGhost: the ghost layer does not cover the robot layer");
  }
  const cv::Rect g = ghost.bounds;
  const cv::Rect area =
      cv::Rect(g.x * downscale, g.y * downscale, g.width * downscale, g.height * downscale) &
      cv::Rect(0, 0, robot.alpha.cols, robot.alpha.rows);
  if (area.area() <= 0) return;
  const bool outline = look.style == GhostStyle::kOutline;
  const float opacity = outline ? 1.0f : std::clamp(look.opacity, 0.0f, 1.0f);
  const float tint = outline ? 1.0f : std::clamp(look.tint, 0.0f, 1.0f);
  int x0 = area.x + area.width, y0 = area.y + area.height, x1 = -1, y1 = -1;
  for (int y = area.y; y < area.y + area.height; ++y) {
    const int gy = std::min(y / downscale, ghost.alpha.rows - 1);
    const float* ga = ghost.alpha.ptr<float>(gy);
    const float* gd = ghost.depth.ptr<float>(gy);
    const cv::Vec3b* gc = ghost.colour.ptr<cv::Vec3b>(gy);
    float* ra = robot.alpha.ptr<float>(y);
    float* rd = robot.depth.ptr<float>(y);
    int* rid = robot.id.ptr<int>(y);
    cv::Vec3b* rc = robot.colour.ptr<cv::Vec3b>(y);
    for (int x = area.x; x < area.x + area.width; ++x) {
      const int gx = std::min(x / downscale, ghost.alpha.cols - 1);
      if (ga[gx] <= 0.5f) continue;
      if (outline && !onSilhouette(ghost.alpha, gx, gy)) continue;
      if (ra[x] > 0.0f && rd[x] <= gd[gx]) continue;  // the robot is in front
      // Ghost over robot: A = a + (1 - a) ra, C = (a cg + (1 - a) ra cr) / A.
      const float a = opacity;
      const float below = (1.0f - a) * ra[x];
      const float total = a + below;
      for (int c = 0; c < 3; ++c) {
        const float cg = (1.0f - tint) * gc[gx][c] + tint * look.colour[c];
        rc[x][c] = cv::saturate_cast<uchar>((a * cg + below * rc[x][c]) / total);
      }
      ra[x] = total;
      rd[x] = gd[gx];
      rid[x] = 0;
      x0 = std::min(x0, x);
      x1 = std::max(x1, x);
      y0 = std::min(y0, y);
      y1 = y;
    }
  }
  if (x1 >= 0) robot.bounds |= cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
}

}  // namespace spir
