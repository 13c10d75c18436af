#include <omp.h>
#include <unistd.h>

#include <boost/program_options.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "apps/command_line.h"
#include "apps/commands.h"
#include "apps/pause_meter.h"
#include "apps/stop_signal.h"
#include "io/scene.h"
#include "io/shell_word.h"
#include "sim/chute_run.h"
#include "sim/memory_estimate.h"

namespace po = boost::program_options;

namespace powderflow::apps {
namespace {

using Clock = std::chrono::steady_clock;

std::string duration_text(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  std::ostringstream out;
  const long s = std::lround(seconds);
  if (s >= 3600)
    out << s / 3600 << "h" << (s % 3600) / 60 << "m";
  else if (s >= 60)
    out << s / 60 << "m" << s % 60 << "s";
  else
    out << s << "s";
  return out.str();
}

// One status line on stderr: rewritten in place (\r) on a terminal, at most
// 4 times a second; a new line every 10 s otherwise (logs, CI).
class ProgressBar {
 public:
  explicit ProgressBar(bool enabled) : enabled_(enabled), tty_(isatty(STDERR_FILENO) != 0) {}

  void update(const sim::RunProgress& p) {
    if (!enabled_) return;
    const auto now = Clock::now();
    if (p.settling != settling_ || !started_) {
      settling_ = p.settling;
      phase_start_ = now;
      phase_step0_ = p.step;
      started_ = true;
      last_ = now;  // the first line of a phase waits for a rate to show
    }
    const double since = std::chrono::duration<double>(now - last_).count();
    if (since < (tty_ ? 0.25 : 10.0)) return;
    last_ = now;
    const double elapsed = std::chrono::duration<double>(now - phase_start_).count();
    const double done = static_cast<double>(p.step - phase_step0_);
    const double rate = elapsed > 0 ? done / elapsed : 0.0;
    const double eta = rate > 0 ? static_cast<double>(p.total_steps - p.step) / rate : NAN;
    char line[256];
    std::snprintf(line, sizeof line,
                  "%s t = %.4g tau  step %lld/%lld  %.3g steps/s  %.3g particle-steps/s  ETA %s  "
                  "KE %.4g",
                  p.settling ? "[filling]" : "[flow]", p.time, static_cast<long long>(p.step),
                  static_cast<long long>(p.total_steps), rate, rate * static_cast<double>(p.particles),
                  duration_text(eta).c_str(), p.kinetic_energy);
    const std::size_t used = std::strlen(line);
    std::snprintf(line + used, sizeof line - used, "%s", sim::drain_counts_text(p).c_str());
    if (tty_) {
      std::fprintf(stderr, "\r%-120s", line);
      dirty_ = true;
    } else {
      std::fprintf(stderr, "%s\n", line);
    }
    std::fflush(stderr);
  }

  void end_line() {
    if (dirty_) std::fputc('\n', stderr);
    dirty_ = false;
  }

 private:
  bool enabled_, tty_;
  bool started_ = false, settling_ = false, dirty_ = false;
  std::int64_t phase_step0_ = 0;
  Clock::time_point phase_start_{}, last_{};
};

// paused: seconds the run was stopped (PauseMeter), left out of its rate.
void print_summary(const sim::RunSummary& s, const std::string& path, double paused) {
  std::cout << "run summary (" << path << ")\n";
  for (int k = 0; k < io::kNumSpecies; ++k) {
    std::cout << "  " << io::kSpeciesNames[k] << " particles: " << s.count[k] << "\n";
  }
  std::cout << "  steps: " << s.settle_steps << " filling + " << s.flow_steps << " flow\n"
            << "  wall time: " << duration_text(s.wall_seconds) << " (" << s.wall_seconds << " s";
  if (paused > 0.0) std::cout << ", of it " << paused << " s paused (SIGSTOP)";
  std::cout << ")\n"
            << "  particle-steps/s: "
            << rate_without_pause(s.particle_steps_per_second, s.stepping_seconds, paused)
            << " (mobile particles" << (paused > 0.0 ? ", while it ran" : "") << ")\n"
            << "  neighbour-list rebuilds: " << s.neighbor_rebuilds << "\n"
            << "  drained (fell out of the chute): " << s.drained << "\n"
            << "  recycled (fell out and re-entered above the flow, bed.drain = recycle): " << s.recycled
            << "\n"
            << "  frames written: " << s.frames_written << " (" << s.frames_in_file << " in file)\n"
            << "  flow time reached: " << s.final_time << " tau\n"
            << "  steady state: ";
  if (s.steady_state_time)
    std::cout << "since t = " << *s.steady_state_time << " tau\n";
  else
    std::cout << "not reached\n";
}

// Refuses up front a scene whose estimated memory exceeds what the machine
// has free, rather than being killed by the out-of-memory killer later.
void refuse_if_too_large(const io::Scene& scene) {
  const sim::MemoryEstimate need = sim::estimate_memory(scene);
  const auto available = sim::available_memory_bytes();
  if (!available || need.total_bytes <= *available) return;
  constexpr double kGiB = 1024.0 * 1024.0 * 1024.0;
  std::ostringstream msg;
  msg << std::fixed << std::setprecision(2) << scene.source << ": the scene needs an estimated "
      << need.total_bytes / kGiB << " GiB (" << need.particles << " particles x "
      << std::setprecision(0) << need.bytes_per_particle << " bytes + " << std::setprecision(2)
      << need.fixed_bytes / kGiB << " GiB), more than the " << *available / kGiB
      << " GiB of memory available (MemAvailable in /proc/meminfo); reduce bulk.count or the box";
  throw std::runtime_error(msg.str());
}

}  // namespace

int cmd_run(const Args& args) {
  po::options_description opts(
      "powderflow run SCENE.ini -o run.h5 [--set key=value ...] [--threads N] [--force] [--quiet]\n"
      "powderflow run --restart run.h5 [-o segment.h5 [--checkpoint-only]] [--set run.duration=...] [--threads N]");
  std::string scene_path, output, restart;
  std::vector<std::string> overrides;
  int threads = 1;
  opts.add_options()("help,h", "this help")("scene", po::value(&scene_path), "scene file")(
      "output,o", po::value(&output), "trajectory file to write (H5MD)")(
      "set", po::value(&overrides)->composing(), "override a scene key, e.g. --set run.time_step=1e-4")(
      "threads", po::value(&threads)->default_value(1), "OpenMP threads (results do not depend on it)")(
      "force", "overwrite an existing output file")("quiet", "no progress bar or start-up report")(
      "restart", po::value(&restart),
      "continue FILE from its last checkpoint: in place, or with -o into a new file (a segment)")(
      "checkpoint-only", "with --restart and -o: write only the checkpoint (to carry a run elsewhere)");
  const auto parsed = parse_options(args, opts, "scene", 1);
  if (!parsed) return 0;
  const po::variables_map& vm = *parsed;
  if (threads < 1) throw std::runtime_error("--threads must be >= 1, got " + std::to_string(threads));
  omp_set_num_threads(threads);
  const bool quiet = vm.count("quiet") > 0;

  ProgressBar bar(!quiet);
  sim::RunOptions options;
  options.overwrite = vm.count("force") > 0;
  options.progress = [&](const sim::RunProgress& p) { bar.update(p); };
  if (!quiet) {
    options.info = [](const std::string& line) { std::cerr << line << "\n"; };
    if (threads > 1 && std::getenv("OMP_WAIT_POLICY") == nullptr) {
      // libgomp spins at every barrier by default: on a loaded machine a
      // waiting thread burns the time slice its partner needs (measured: 13x slower).
      std::cerr << "hint: on a machine shared with other jobs set OMP_WAIT_POLICY=passive\n";
    }
  }

  options.stop = stop_on_signals(
      "\npowderflow run: stopping at the next frame, with a checkpoint; signal again to kill now\n");

  sim::RunSummary summary;
  const PauseMeter pauses;
  try {
    const bool checkpoint_only = vm.count("checkpoint-only") > 0;
    if (checkpoint_only && (restart.empty() || output.empty())) {
      throw std::runtime_error("--checkpoint-only needs --restart FILE and -o NEW.h5");
    }
    if (!restart.empty()) {
      if (!scene_path.empty()) {
        throw std::runtime_error("--restart FILE takes the scene stored in FILE: give no scene file");
      }
      options.restart_overrides = overrides;
      if (output.empty()) {
        options.output = restart;
        summary = sim::continue_chute(restart, options);
      } else {
        options.output = output;
        options.checkpoint_only = checkpoint_only;
        summary = sim::continue_chute_into(restart, options);
      }
    } else {
      if (scene_path.empty())
        throw std::runtime_error("expected a scene file: powderflow run SCENE.ini -o run.h5");
      if (output.empty()) throw std::runtime_error("expected an output file: -o run.h5");
      const io::Scene scene = io::read_scene(scene_path, overrides);
      refuse_if_too_large(scene);
      options.output = output;
      summary = sim::run_chute(scene, options);
    }
  } catch (...) {
    bar.end_line();
    throw;
  }
  bar.end_line();
  print_summary(summary, options.output, pauses.seconds());
  if (summary.stopped) {
    std::cerr << "powderflow run: stopped by signal " << stop_signal() << " at t = " << summary.final_time
              << " tau; continue with powderflow run --restart " << io::shell_word(options.output) << "\n";
    return 128 + stop_signal();
  }
  return 0;
}

}  // namespace powderflow::apps
