// x11_screenshot: writes the X display's root window as a PNG, for the
// spir_view test under Xvfb, and prints its statistics.
//
//   x11_screenshot OUT.png          (uses $DISPLAY) -> "mean M stddev S"
//   x11_screenshot --diff A.png B.png                -> "mean abs diff D"
//   x11_screenshot --count A.png B G R TOL           -> "pixels N"
//     (pixels whose every BGR channel is within TOL of B G R: a drawn
//     colour, such as the guide lines', counted whatever the scene behind)

#include <X11/Xlib.h>
#include <X11/Xutil.h>
#include <opencv2/imgcodecs.hpp>

#include <opencv2/core.hpp>

#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace {

int countColour(char** argv) {
  const cv::Mat image = cv::imread(argv[2]);
  if (image.empty()) {
    std::fprintf(stderr, "x11_screenshot: cannot read %s\n", argv[2]);
    return 1;
  }
  const int b = std::atoi(argv[3]), g = std::atoi(argv[4]), r = std::atoi(argv[5]);
  const int tolerance = std::atoi(argv[6]);
  cv::Mat mask;
  cv::inRange(image, cv::Scalar(b - tolerance, g - tolerance, r - tolerance),
              cv::Scalar(b + tolerance, g + tolerance, r + tolerance), mask);
  std::printf("pixels %d\n", cv::countNonZero(mask));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 7 && std::strcmp(argv[1], "--count") == 0) return countColour(argv);
  if (argc == 4 && std::strcmp(argv[1], "--diff") == 0) {
    const cv::Mat a = cv::imread(argv[2]);
    const cv::Mat b = cv::imread(argv[3]);
    if (a.empty() || b.empty() || a.size() != b.size()) {
      std::fprintf(stderr, "x11_screenshot: cannot compare %s and %s\n", argv[2], argv[3]);
      return 1;
    }
    cv::Mat diff;
    cv::absdiff(a, b, diff);
    const cv::Scalar m = cv::mean(diff);
    std::printf("mean abs diff %.2f\n", (m[0] + m[1] + m[2]) / 3);
    return 0;
  }
  if (argc != 2) {
    std::fprintf(stderr, "usage: x11_screenshot OUT.png\n");
    return 2;
  }
  Display* display = XOpenDisplay(nullptr);
  if (!display) {
    std::fprintf(stderr, "x11_screenshot: cannot open the display (is DISPLAY set?)\n");
    return 1;
  }
  const Window root = DefaultRootWindow(display);
  XWindowAttributes attributes;
  XGetWindowAttributes(display, root, &attributes);
  XImage* image = XGetImage(display, root, 0, 0, static_cast<unsigned>(attributes.width),
                            static_cast<unsigned>(attributes.height), AllPlanes, ZPixmap);
  if (!image) {
    std::fprintf(stderr, "x11_screenshot: XGetImage failed\n");
    XCloseDisplay(display);
    return 1;
  }
  cv::Mat out(attributes.height, attributes.width, CV_8UC3);
  for (int y = 0; y < attributes.height; ++y) {
    for (int x = 0; x < attributes.width; ++x) {
      const unsigned long p = XGetPixel(image, x, y);
      out.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<unsigned char>(p & image->blue_mask),
                                          static_cast<unsigned char>((p & image->green_mask) >> 8),
                                          static_cast<unsigned char>((p & image->red_mask) >> 16));
    }
  }
  XDestroyImage(image);
  XCloseDisplay(display);
  if (!cv::imwrite(argv[1], out)) {
    std::fprintf(stderr, "x11_screenshot: cannot write %s\n", argv[1]);
    return 1;
  }
  cv::Scalar mean, stddev;
  cv::meanStdDev(out, mean, stddev);
  std::printf("%s: %dx%d mean %.1f stddev %.1f\n", argv[1], out.cols, out.rows,
              (mean[0] + mean[1] + mean[2]) / 3, (stddev[0] + stddev[1] + stddev[2]) / 3);
  return 0;
}
