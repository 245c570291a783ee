#include "replay/front_view.h"

#include <sstream>

namespace spir::samples {

PixelRect letterboxCrop(cv::Size image, cv::Size output) {
  const double w = image.width;
  const double h = image.height;
  const double aspect = static_cast<double>(output.width) / output.height;
  return w / h > aspect ? PixelRect{-0.5, -0.5 + 0.5 * (h - w / aspect), w, w / aspect}
                        : PixelRect{-0.5 + 0.5 * (w - h * aspect), -0.5, h * aspect, h};
}

void drawFrontView(const Compositor& compositor, const cv::Mat& image, const HudInfo& hud,
                   cv::Mat& out) {
  compositor.resample(image, letterboxCrop(image.size(), out.size()), out);
  HudText text;
  writeHudText(hud, StaleLimits{}, text);
  compositor.overlay(nullptr, nullptr, &text, out);
}

void drawFrontWaiting(cv::Mat& out) {
  paintWaitingScreen("waiting for the front camera", out);
}

bool parseSize(const std::string& text, int& width, int& height) {
  char x = 0;
  std::istringstream in(text);
  return static_cast<bool>(in >> width >> x >> height) && x == 'x' && in.peek() == EOF &&
         width > 0 && height > 0;
}

}  // namespace spir::samples
