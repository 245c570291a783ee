#pragma once
// Whether a program that opens a window has a display to open it on. Qt,
// under OpenCV's windows, aborts the process (SIGABRT) when it finds none;
// the programs ask first and say so instead. Reads the environment only;
// thread-safe.

#include <string>

namespace spir::samples {

/// "" when a window can be opened: $DISPLAY (X11) or $WAYLAND_DISPLAY is
/// set, or $QT_QPA_PLATFORM names a platform that needs neither. Otherwise
/// why not, followed by `what_else` (what the program can do instead).
std::string displayRefusal(const std::string& what_else);

}  // namespace spir::samples
