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

std::string sizeRefusal(const std::string& text, int& width, int& height, int panes) {
  char x = 0;
  int w = 0, h = 0;
  std::istringstream in(text);
  if (!(in >> w >> x >> h) || x != 'x' || in.peek() != EOF || w <= 0 || h <= 0) {
    return "expected WIDTHxHEIGHT, such as 640x480";
  }
  if (std::min(w, h) < kMinFrameSide || std::max(w, h) > kMaxFrameSide) {
    return "each side must be " + std::to_string(kMinFrameSide) + " to " +
           std::to_string(kMaxFrameSide) + " pixels";
  }
  const long long pixels = static_cast<long long>(w) * h * std::max(panes, 1);
  if (pixels > kMaxFramePixels) {
    return std::to_string(pixels) + " pixels" +
           (panes > 1 ? " in " + std::to_string(panes) + " panes" : "") +
           " is beyond the budget of " + std::to_string(kMaxFramePixels) + " (7680x4320)";
  }
  width = w;
  height = h;
  return "";
}

bool parseSize(const std::string& text, int& width, int& height) {
  return sizeRefusal(text, width, height).empty();
}

}  // namespace spir::samples
