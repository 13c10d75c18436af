// PauseMeter: the time the process was stopped (SIGSTOP until SIGCONT), and
// nothing while it runs, sleeps or is stopped for less than the threshold.
#include "apps/pause_meter.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>
#include <vector>

namespace powderflow::apps {
namespace {

using namespace std::chrono_literals;

// A child stops this process and continues it `pause` later, as a session
// does with `kill -STOP` / `kill -CONT`.
void stopped_for(std::chrono::milliseconds pause) {
  const pid_t parent = getpid();
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    kill(parent, SIGSTOP);
    const timespec t{static_cast<time_t>(pause.count() / 1000),
                     static_cast<long>(pause.count() % 1000) * 1000000L};
    nanosleep(&t, nullptr);
    kill(parent, SIGCONT);
    _exit(0);
  }
  int status = 0;
  waitpid(child, &status, 0);
}

TEST(PauseMeter, CountsTheTimeTheProcessWasStopped) {
  std::mutex mutex;
  std::vector<double> heard;
  const PauseMeter meter([&](double pause) {
    const std::lock_guard lock(mutex);
    heard.push_back(pause);
  });
  std::this_thread::sleep_for(300ms);
  stopped_for(3000ms);
  std::this_thread::sleep_for(600ms);  // a tick after the continue
  EXPECT_NEAR(meter.seconds(), 3.0, 0.3);  // the gap counted less half a 0.25 s tick, on a loaded machine
  const std::lock_guard lock(mutex);
  ASSERT_EQ(heard.size(), 1u);
  EXPECT_EQ(heard[0], meter.seconds());
}

TEST(PauseMeter, CountsNothingWhileTheProcessRunsOrSleeps) {
  const PauseMeter meter;
  std::atomic<bool> done{false};
  std::vector<std::jthread> busy;  // both cores busy, as a run keeps them
  for (unsigned k = 0; k < std::max(2u, std::thread::hardware_concurrency()); ++k) {
    busy.emplace_back([&done] {
      volatile double x = 0;
      while (!done.load()) x = x + 1.0;
    });
  }
  std::this_thread::sleep_for(1500ms);
  done = true;
  busy.clear();
  std::this_thread::sleep_for(500ms);
  EXPECT_EQ(meter.seconds(), 0.0);
}

TEST(PauseMeter, AStopShorterThanTheThresholdIsNotAPause) {
  const PauseMeter meter({}, 100ms, 2000ms);
  stopped_for(1000ms);
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(meter.seconds(), 0.0);
}

// A rate over the time that ran: 100 per second over 10 s of which 5 paused is 200.
TEST(PauseMeter, RateWithoutPauseCountsOnlyTheTimeThatRan) {
  EXPECT_DOUBLE_EQ(rate_without_pause(100.0, 10.0, 5.0), 200.0);
  EXPECT_DOUBLE_EQ(rate_without_pause(100.0, 10.0, 0.0), 100.0);
  EXPECT_DOUBLE_EQ(rate_without_pause(100.0, 10.0, 12.0), 100.0) << "a pause longer than the time timed";
}

}  // namespace
}  // namespace powderflow::apps
