// SIGINT / SIGTERM as a request to stop at the next output frame (with a
// checkpoint) rather than an instant kill; a second signal kills at once (the
// default action, restored by the first). For the long-running commands.
#pragma once

#include <atomic>

namespace powderflow::apps {

// Installs the handler; `message` (a string literal: the handler writes it to
// stderr, async-signal-safe) says what the command does on the first signal.
// Returns the flag the handler sets, for sim::RunOptions::stop.
const std::atomic<bool>* stop_on_signals(const char* message);

// The signal received (0 if none).
int stop_signal();

}  // namespace powderflow::apps
