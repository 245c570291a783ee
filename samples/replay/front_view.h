#pragma once
// What the samples share besides the simulator and the log: the paper's
// condition A screen (the live front-camera image, letterboxed, with the HUD)
// and the WxH option parser.

#include <spir/engine/hud.h>
#include <spir/raster/compositor.h>

#include <opencv2/core/mat.hpp>

#include <string>

namespace spir::samples {

/// The crop (background pixels, edge coordinates) that shows a whole
/// `image` at the output's aspect: the image centred, bars beside or above.
PixelRect letterboxCrop(cv::Size image, cv::Size output);

/// Condition A: `image` letterboxed into `out` (sized CV_8UC3) with the HUD
/// (STALE by the default limits, as the engine's).
void drawFrontView(const Compositor& compositor, const cv::Mat& image, const HudInfo& hud,
                   cv::Mat& out);

/// Condition A before its first image: the waiting screen.
void drawFrontWaiting(cv::Mat& out);

/// "640x480" into width and height; false for anything else.
bool parseSize(const std::string& text, int& width, int& height);

}  // namespace spir::samples
