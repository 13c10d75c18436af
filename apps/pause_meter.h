// How long a timed run was not running: stopped by SIGSTOP / SIGTSTP until
// SIGCONT (as sessions do to free the cores for a while), or its machine
// suspended. A wall time that includes such a pause misstates the run's pace.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>

namespace powderflow::apps {

// A thread that wakes every `tick` and reads the steady clock; a gap longer
// than `threshold` between two readings is a pause (it began up to a tick
// after the first reading and the second follows its end: counted less half a tick).
// A stopped process stops all its threads, so the gap is the pause; a thread
// merely kept waiting by a busy machine is late by far less than the threshold.
// `on_pause` (if any) hears each pause's seconds as it ends, on that thread.
class PauseMeter {
 public:
  explicit PauseMeter(std::function<void(double)> on_pause = {},
                      std::chrono::milliseconds tick = std::chrono::milliseconds(250),
                      std::chrono::milliseconds threshold = std::chrono::milliseconds(2000));

  // Seconds paused so far (a pause still going on is not counted until it ends).
  double seconds() const { return paused_.load(); }

 private:
  std::atomic<double> paused_{0.0};
  std::mutex mutex_;
  std::condition_variable_any wake_;
  std::jthread thread_;  // last: it uses the members above; its destructor stops and joins it
};

// A rate per second of `seconds` (a run's particle-steps per second of its
// stepping) counted per second it ran, `paused` of them left out.
inline double rate_without_pause(double rate, double seconds, double paused) {
  return seconds > paused ? rate * seconds / (seconds - paused) : rate;
}

}  // namespace powderflow::apps
