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

/// The budget of a frame a program draws (--size, a study's display, a
/// robot's camera): each side 16 to 8192 pixels, and at most 8K UHD's
/// 7680 x 4320 pixels in all (133 MB as BGRA; a frame has several such
/// buffers). Checked before anything is allocated.
inline constexpr int kMinFrameSide = 16;
inline constexpr int kMaxFrameSide = 8192;
inline constexpr long long kMaxFramePixels = 7680LL * 4320;

/// Why "WIDTHxHEIGHT" `text` is not a frame size within the budget, or ""
/// when it is (then width and height are set). `panes` frames side by side
/// share the budget (spir_replay --side-by-side draws 4).
std::string sizeRefusal(const std::string& text, int& width, int& height, int panes = 1);

/// "640x480" into width and height; false for anything else, or beyond the
/// budget (sizeRefusal says which).
bool parseSize(const std::string& text, int& width, int& height);

}  // namespace spir::samples
