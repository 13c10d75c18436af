// An X display for off-screen rendering. Debian's VTK 9.1 renders only
// through X and aborts the process (uncatchably) when none is reachable, so
// every renderer calls ensure_display() first.
#pragma once

#include <mutex>

namespace powderflow::viz {

// Makes sure $DISPLAY names a reachable X server. If it does not, starts a
// private Xvfb on a free display number (chosen by Xvfb itself through
// -displayfd), points $DISPLAY at it, and stops it when the process exits
// (also when killed: Xvfb gets SIGTERM when the calling thread ends, so call
// this from the main thread).
// The screen is at least min_width x min_height. Throws std::runtime_error
// with the remedy (apt-get install xvfb) when Xvfb is not installed or fails.
void ensure_display(int min_width = 1920, int min_height = 1200);

// VTK's X rendering is not safe from several threads at once (a sweep's cases
// analysed side by side, `powderflow sweep --jobs`): every renderer holds this
// lock while it draws.
std::mutex& render_mutex();

}  // namespace powderflow::viz
