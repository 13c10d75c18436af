#include "apps/pause_meter.h"

namespace powderflow::apps {

PauseMeter::PauseMeter(std::function<void(double)> on_pause, std::chrono::milliseconds tick,
                       std::chrono::milliseconds threshold)
    : thread_([this, on_pause = std::move(on_pause), tick, threshold](std::stop_token stop) {
        using clock = std::chrono::steady_clock;
        auto last = clock::now();
        std::unique_lock lock(mutex_);
        for (;;) {
          wake_.wait_for(lock, stop, tick, [] { return false; });  // a stop request wakes it at once
          if (stop.stop_requested()) return;
          const auto now = clock::now();
          if (now - last > threshold) {
            const double pause = std::chrono::duration<double>(now - last - tick / 2).count();
            paused_.store(paused_.load() + pause);
            if (on_pause) on_pause(pause);
          }
          last = now;
        }
      }) {}

}  // namespace powderflow::apps
