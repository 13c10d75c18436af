#include "apps/pause_meter.h"

namespace powderflow::apps {

PauseMeter::PauseMeter(std::chrono::milliseconds tick, std::chrono::milliseconds threshold)
    : thread_([this, tick, threshold](std::stop_token stop) {
        using clock = std::chrono::steady_clock;
        auto last = clock::now();
        std::unique_lock lock(mutex_);
        for (;;) {
          wake_.wait_for(lock, stop, tick, [] { return false; });  // a stop request wakes it at once
          if (stop.stop_requested()) return;
          const auto now = clock::now();
          if (now - last > threshold)
            paused_.store(paused_.load() + std::chrono::duration<double>(now - last - tick / 2).count());
          last = now;
        }
      }) {}

}  // namespace powderflow::apps
