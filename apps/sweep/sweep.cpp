#include "apps/sweep/sweep.h"

#include <omp.h>
#include <sys/stat.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iostream>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include "apps/commands.h"
#include "apps/initial_state.h"
#include "apps/pause_meter.h"
#include "apps/sweep/summary_numbers.h"
#include "io/h5md_reader.h"
#include "io/liggghts_deck.h"
#include "sim/chute_run.h"
#include "sim/engine.h"
#include "viz/display.h"

namespace fs = std::filesystem;

namespace powderflow::apps::sweep {
namespace {

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t") - a + 1);
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error(p.string() + ": cannot read");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error(p.string() + ": cannot write");
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string number_text(double x) {
  std::ostringstream s;
  s.precision(17);
  s << x;
  return s.str();
}

// The scene keys in which a case's stored trajectory or carried checkpoint may differ from the plan:
// the run's length (a later plan may change it; the case is then lengthened in place) and its
// stability checks (a continuation's --continue-set, which does not stick).
enum class RunControl { kLength, kStabilityCheck };
struct RunControlKey {
  const char* key;
  RunControl kind;
  std::string (*value)(const io::Scene&);
};
constexpr RunControlKey kRunControlKeys[] = {
    {"run.duration", RunControl::kLength, [](const io::Scene& s) { return number_text(s.duration); }},
    {"run.after_steady", RunControl::kLength, [](const io::Scene& s) { return number_text(s.after_steady); }},
    {"run.max_overlap", RunControl::kStabilityCheck,
     [](const io::Scene& s) { return number_text(s.max_overlap); }},
    {"run.check_every", RunControl::kStabilityCheck,
     [](const io::Scene& s) { return std::to_string(s.check_every); }},
};

std::optional<RunControl> run_control_kind(const std::string& key) {
  for (const auto& k : kRunControlKeys)
    if (key == k.key) return k.kind;
  return std::nullopt;
}

// "a, b and c": the run-control keys of one kind, or all of them.
std::string run_control_key_list(std::optional<RunControl> kind, const std::string& last_joint) {
  std::vector<std::string> keys;
  for (const auto& k : kRunControlKeys)
    if (!kind || k.kind == *kind) keys.emplace_back(k.key);
  std::string text;
  for (std::size_t i = 0; i < keys.size(); ++i)
    text += (i == 0 ? "" : i + 1 == keys.size() ? last_joint : ", ") + keys[i];
  return text;
}

// The scene's run-control values as --set overrides (key=value, exact).
std::vector<std::string> run_control_of(const io::Scene& scene) {
  std::vector<std::string> overrides;
  for (const auto& k : kRunControlKeys) overrides.push_back(std::string(k.key) + "=" + k.value(scene));
  return overrides;
}

enum class TrajectoryState { kMissing, kComplete, kContinuable, kUnusable };

struct TrajectoryInfo {
  TrajectoryState state = TrajectoryState::kMissing;
  double last_time = 0;
};

// A trajectory is complete when its last frame reaches the scene's duration
// (within half an output interval: frames fall on multiples of it), or, with
// run.after_steady, that long after its recorded steady-state start.
TrajectoryInfo inspect_trajectory(const fs::path& traj, const io::Scene& scene) {
  if (!fs::exists(traj)) return {};
  std::optional<io::H5mdReader> reader;
  try {
    reader.emplace(traj.string());
  } catch (const std::exception&) {
    return {TrajectoryState::kUnusable, 0};  // killed before its first flush
  }
  if (reader->scene().resolved != io::to_ini(scene)) {
    const io::Scene stored =
        io::parse_scene(reader->scene().resolved, traj.string() + " (stored scene)", run_control_of(scene));
    if (io::to_ini(stored) != io::to_ini(scene)) {
      throw std::runtime_error(traj.string() +
                               " was made with other scene parameters than this sweep's case (only " +
                               run_control_key_list(std::nullopt, " and ") +
                               " may change); use a new --out folder (or remove the case folder)");
    }
  }
  const double last = reader->num_frames() > 0 ? reader->times().back() : 0.0;
  double end = scene.duration - 0.5 * scene.output_interval;
  if (const auto t_s = reader->steady_state_time(); t_s && scene.after_steady > 0.0) {
    end = std::min(end, *t_s + scene.after_steady - 0.5 * scene.time_step);
  }
  if (reader->num_frames() > 0 && last >= end) {
    return {TrajectoryState::kComplete, last};
  }
  return {reader->has_checkpoint() ? TrajectoryState::kContinuable : TrajectoryState::kUnusable, last};
}

// A case carried between machines (docs/sweep.md "Carrying a case"):
// case/carry/checkpoint.h5 (the state to continue from, one frame) and
// case/carry/segment-STEP/ (the analysis of each trajectory segment parked or
// finished, STEP = its first frame's step).
fs::path carried_checkpoint(const Case& c) { return c.dir / "carry" / "checkpoint.h5"; }

std::vector<fs::path> carried_segments(const Case& c) {
  std::vector<fs::path> out;
  const fs::path dir = c.dir / "carry";
  if (!fs::is_directory(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (e.is_directory() && name.rfind("segment-", 0) == 0 && name.find(".partial") == std::string::npos) {
      out.push_back(e.path());
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string segment_name(std::int64_t first_step) {
  char name[40];
  std::snprintf(name, sizeof name, "segment-%012lld", static_cast<long long>(first_step));
  return name;
}

// Where a park keeps an unfinished run.h5: case/segment-STEP.h5, or segment-STEP-K.h5 when an
// earlier park of a run from the same checkpoint (a stop met again) kept one there.
fs::path unused_segment_file(const Case& c, std::int64_t first_step) {
  const std::string base = segment_name(first_step);
  fs::path path = c.dir / (base + ".h5");
  for (int k = 2; fs::exists(path); ++k) path = c.dir / (base + "-" + std::to_string(k) + ".h5");
  return path;
}

// One stretch of a case's run as sweep.log records it: its start line
// ("running", "continuing from … (t = X tau") and, if it was stopped, its
// "stopped at t = T tau after S s" line. A run with neither that nor a "run
// finished" line was killed at once, or is still running.
struct LoggedRun {
  std::time_t started = 0;
  double from_time = 0.0;  // tau of flow at the start; a fresh run starts with the filling
  bool with_filling = false;
  std::optional<double> to_time, seconds;  // from the stop line, net of its pauses
  double paused = 0.0;                     // the pause lines' seconds so far
  bool ended = false;                      // a stop or finish line
};

std::optional<std::time_t> parse_utc(const std::string& text) {
  std::tm tm{};
  if (std::sscanf(text.c_str(), "%4d-%2d-%2dT%2d:%2d:%2dZ", &tm.tm_year, &tm.tm_mon, &tm.tm_mday, &tm.tm_hour,
                  &tm.tm_min, &tm.tm_sec) != 6)
    return std::nullopt;
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  return timegm(&tm);
}

// A stop or finish line's note of the time the run was stopped (PauseMeter),
// and the line each pause writes as it ends.
constexpr const char* kPausedText = "paused (SIGSTOP), not counted in the pace";
constexpr const char* kPauseLine = "was paused (SIGSTOP) for ";

// The log line that records a killed run (record_killed_run) ends it, so it is recorded once.
constexpr const char* kKilledRecorded = "killed run recorded in wall.json";

// The case's last run in the log (a failure ends it), or none.
std::optional<LoggedRun> last_logged_run(const fs::path& log, const std::string& name) {
  std::ifstream in(log);
  std::optional<LoggedRun> last;
  const std::string tag = " " + name + ": ";
  for (std::string line; std::getline(in, line);) {
    const auto at = line.find(tag);
    if (at == std::string::npos) continue;
    const auto started = parse_utc(line.substr(0, at));
    if (!started) continue;
    const std::string what = line.substr(at + tag.size());
    if (what == "running") {
      last = LoggedRun{*started, 0.0, true, std::nullopt, std::nullopt, 0.0, false};
    } else if (what.rfind("continuing from ", 0) == 0) {
      double from = 0.0;
      const auto t = what.find("(t = ");
      if (t == std::string::npos || std::sscanf(what.c_str() + t, "(t = %lf", &from) != 1) continue;
      last = LoggedRun{*started, from, false, std::nullopt, std::nullopt, 0.0, false};
    } else if (what.rfind(kPauseLine, 0) == 0 && last && !last->ended) {
      double paused = 0.0;
      if (std::sscanf(what.c_str() + std::strlen(kPauseLine), "%lf", &paused) == 1) last->paused += paused;
    } else if (what.rfind("stopped at t = ", 0) == 0 && last) {
      double to = 0.0, seconds = 0.0;
      if (std::sscanf(what.c_str(), "stopped at t = %lf tau after %lf s", &to, &seconds) == 2) {
        // The pace leaves out the time it was stopped.
        double paused = 0.0;
        const auto comma = what.find(", ");
        if (comma != std::string::npos && what.find(kPausedText) != std::string::npos)
          std::sscanf(what.c_str() + comma, ", %lf s of it", &paused);
        last->to_time = to;
        last->seconds = seconds - paused;
        last->ended = true;
      }
    } else if ((what.rfind("run finished in ", 0) == 0 || what.rfind(kKilledRecorded, 0) == 0) && last) {
      last->ended = true;
    } else if (what.rfind("failed", 0) == 0) {
      last.reset();
    }
  }
  return last;
}

// case/wall.json: every run of the case (its wall time, the span of flow it ran
// and where), so the report can give the case's wall time, not only its last
// run's (a carried case runs in many pieces). A run killed at once is recorded
// when the case is next parked or run here (record_killed_run).
fs::path wall_record(const Case& c) { return c.dir / "wall.json"; }

std::string machine_text() {
  std::string cpu = "unknown CPU";
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("model name", 0) != 0 || line.find(':') == std::string::npos) continue;
    cpu = line.substr(line.find(':') + 1);
    cpu.erase(0, cpu.find_first_not_of(" \t"));
    break;
  }
  return cpu + ", " + std::to_string(std::thread::hardware_concurrency()) + " hardware threads";
}

// paused: seconds of `seconds` the run was stopped (PauseMeter; for a run
// killed at once, its pause lines in sweep.log).
void record_run(const Case& c, double from_time, double to_time, double seconds, double paused, int threads,
                int jobs, const std::string& ended, const std::vector<std::string>& continue_set = {}) {
  const fs::path path = wall_record(c), partial = path.string() + ".partial";
  io::Json record = fs::exists(path) ? io::Json::parse(read_text(path), path.string()) : io::Json::object();
  io::Json run = io::Json::object();
  run["ended"] = ended + " " + utc_now();
  run["from_time"] = from_time;
  run["to_time"] = to_time;
  run["wall_seconds"] = seconds;
  run["paused_seconds"] = paused;
  if (threads > 0) run["threads"] = threads;
  if (jobs > 0) run["jobs"] = jobs;
  run["machine"] = machine_text();
  for (const auto& o : continue_set) run["continue_set"].push_back(o);
  record["runs"].push_back(std::move(run));
  fs::create_directories(path.parent_path());
  write_text(partial, record.dump());
  fs::rename(partial, path);  // a kill while writing leaves the old record whole
}

// The case's last run in sweep.log has no stop or finish line, and its run.h5 is
// here: it was killed at once (SIGKILL, a session cut off). It ran from its start
// line to run.h5's last write.
void record_killed_run(const Plan& plan, const Case& c, const fs::path& traj) {
  const auto logged = last_logged_run(plan.out / "sweep.log", c.dir.filename().string());
  struct stat st {};
  if (!logged || logged->ended || stat(traj.c_str(), &st) != 0) return;
  const TrajectoryInfo info = inspect_trajectory(traj, c.scene);
  if (info.state != TrajectoryState::kContinuable && info.state != TrajectoryState::kComplete) return;
  record_run(c, logged->from_time, info.last_time, std::max(0.0, std::difftime(st.st_mtime, logged->started)),
             logged->paused, 0, 0,
             "killed (timed from its sweep.log start line to run.h5's last write), recorded");
  log_line(plan.out, c.dir.filename().string() + ": " + kKilledRecorded +
                         " (its start line has no stop line), timed to run.h5's last write (t = " +
                         number_text(info.last_time) + " tau)");
}

void add_machine(WallRecord& w, const std::string& machine) {
  if (std::find(w.machines.begin(), w.machines.end(), machine) == w.machines.end())
    w.machines.push_back(machine);
}

// case_info: case.json, whose one run stands in for a case with no wall.json
// (folders from before it); null when only wall.json's validity matters.
WallRecord read_wall(const Case& c, const io::Json& case_info) {
  WallRecord w;
  if (!fs::exists(wall_record(c))) {
    if (const io::Json* run = case_info.find("run")) {
      if (const io::Json* s = run->find("wall_seconds"); s && s->is_number()) {
        w.seconds = s->as_number();
        w.runs = 1;
        if (const io::Json* m = run->find("machine"); m && m->is_string())
          add_machine(w, m->as_string());
        else
          w.runs_without_machine = 1;
      }
    }
    return w;
  }
  const io::Json record = io::Json::parse(read_text(wall_record(c)), wall_record(c).string());
  const io::Json* runs = record.find("runs");
  if (runs == nullptr || !runs->is_array())
    throw std::runtime_error(wall_record(c).string() + ": expected an array \"runs\"");
  for (const io::Json& run : runs->as_array()) {
    const io::Json* s = run.find("wall_seconds");
    if (s == nullptr || !s->is_number())
      throw std::runtime_error(wall_record(c).string() + ": a run without a number \"wall_seconds\"");
    const io::Json* p = run.find("paused_seconds");
    const double paused = p != nullptr && p->is_number() ? p->as_number() : 0.0;
    w.seconds += s->as_number() - paused;
    w.paused_seconds += paused;
    ++w.runs;
    const io::Json* m = run.find("machine");
    if (m == nullptr || !m->is_string())
      ++w.runs_without_machine;  // killed, or backfilled from sweep.log (scripts/wall_from_log.py)
    else
      add_machine(w, m->as_string());
  }
  return w;
}

bool analysed(const Case& c) {
  return fs::exists(c.dir / "analysis" / "summary.json") && fs::exists(c.dir / "case.json");
}

// Progress of a case at most every 30 s (sweeps run for hours in the background).
std::function<void(const sim::RunProgress&)> progress_printer(const std::string& name) {
  auto last = std::make_shared<std::chrono::steady_clock::time_point>(std::chrono::steady_clock::now());
  return [name, last](const sim::RunProgress& p) {
    if (seconds_since(*last) < 30) return;
    *last = std::chrono::steady_clock::now();
    std::ostringstream line;  // one write: cases side by side (--jobs) share stderr
    line << "  " << name << (p.settling ? " [filling]" : " [flow]") << " step " << p.step << "/"
         << p.total_steps << " t = " << p.time << " tau" << sim::drain_counts_text(p) << "\n";
    std::cerr << line.str();
  };
}

// powderflow analyze into case/analysis (written to analysis.partial first, so
// a kill leaves no summary behind that looks finished). `from`: start of the
// averaging window; unset = analyze's own rule (recorded or detected steady state).
void analyze_into(const Case& c, std::vector<std::string> args, std::optional<double> from) {
  const fs::path partial = c.dir / "analysis.partial", final_dir = c.dir / "analysis";
  fs::remove_all(partial);
  args.insert(args.end(), {"--out", partial.string()});
  if (from) args.insert(args.end(), {"--from", number_text(*from)});
  cmd_analyze(args);
  fs::remove_all(final_dir);
  fs::rename(partial, final_dir);
}

// The analysis of this machine's trajectory segment into carry/segment-STEP/
// (replaced if it exists: analysing the same file again gives the same folder),
// without the per-particle coverage (the largest file; carried folders are committed).
// `to`: the segment's end where its frames run past its checkpoint (the next
// segment starts from the checkpoint and writes those times again).
void analyze_segment(const Case& c, const fs::path& traj, std::optional<double> from,
                     std::optional<double> to = std::nullopt) {
  std::int64_t first_step = 0;
  {
    const io::H5mdReader reader(traj.string());
    if (reader.num_frames() == 0) throw std::runtime_error(traj.string() + ": no frames");
    first_step = reader.steps().front();
  }
  const fs::path final_dir = c.dir / "carry" / segment_name(first_step);
  const fs::path partial = final_dir.string() + ".partial";
  fs::remove_all(partial);
  std::vector<std::string> args = {traj.string(), "--out", partial.string()};
  if (from) args.insert(args.end(), {"--from", number_text(*from)});
  if (to) args.insert(args.end(), {"--to", number_text(*to)});
  cmd_analyze(args);
  fs::remove(partial / "coverage_particles.csv");
  fs::remove_all(final_dir);
  fs::rename(partial, final_dir);
}

// The carried segments' analyses merged into final_dir (powderflow merge;
// written to final_dir.partial first, removed if the merge fails).
void merge_segments_to(const Case& c, const fs::path& final_dir) {
  const fs::path partial = final_dir.string() + ".partial";
  fs::remove_all(partial);
  fs::create_directories(final_dir.parent_path());
  std::vector<std::string> args;
  for (const auto& seg : carried_segments(c)) args.push_back(seg.string());
  args.insert(args.end(), {"--out", partial.string()});
  try {
    cmd_merge(args);
  } catch (const std::exception& e) {
    fs::remove_all(partial);
    throw std::runtime_error((c.dir / "carry").string() + ": its segment analyses do not merge: " + e.what());
  }
  fs::remove_all(final_dir);
  fs::rename(partial, final_dir);
}

// case/analysis from the carried segments.
void merge_segments_into(const Case& c) { merge_segments_to(c, c.dir / "analysis"); }

// carry/checkpoint.h5 from the trajectory's last checkpoint, replaced atomically.
void write_carried_checkpoint(const Case& c, const fs::path& traj) {
  const fs::path target = carried_checkpoint(c), partial = target.string() + ".partial";
  fs::create_directories(target.parent_path());
  sim::RunOptions options;
  options.output = partial.string();
  options.overwrite = true;
  options.checkpoint_only = true;
  sim::continue_chute_into(traj.string(), options);
  fs::rename(partial, target);
}

void write_case_info(const Case& c, const Plan& plan, io::Json run, bool steady, double from_time,
                     const std::string& rule) {
  io::Json info;
  info["key"] = plan.vary.key;
  info["value"] = c.value;
  info["value_text"] = c.value_text;
  info["run"] = std::move(run);
  info["window"]["steady"] = steady;
  info["window"]["rule"] = rule;
  info["window"]["from_time"] = from_time;
  write_text(c.dir / "case.json", info.dump());
}

}  // namespace

Vary parse_vary(const std::string& text, const std::string& option, bool distinct) {
  const auto eq = text.find('=');
  if (eq == std::string::npos) {
    throw std::runtime_error(option + " '" + text +
                             "': expected key=v1,v2,..., e.g. lubricant.number_ratio=0,100,300");
  }
  Vary v;
  v.key = trim(text.substr(0, eq));
  bool known = false;
  for (const auto& k : io::scene_keys()) known = known || k.key == v.key;
  if (!known) {
    throw std::runtime_error(option + ": unknown scene key '" + v.key +
                             "' (see docs/scene-format.md for the keys)");
  }
  std::stringstream list(text.substr(eq + 1));
  std::string item;
  while (std::getline(list, item, ',')) {
    item = trim(item);
    std::size_t used = 0;
    double x = NAN;
    try {
      x = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (item.empty() || used != item.size() || !std::isfinite(x)) {
      throw std::runtime_error(option + " " + v.key + ": '" + item + "' is not a number (expected e.g. " +
                               v.key + "=0,100,300)");
    }
    if (distinct && std::find(v.values.begin(), v.values.end(), x) != v.values.end()) {
      throw std::runtime_error(option + " " + v.key + ": value " + item + " given twice");
    }
    v.value_texts.push_back(item);
    v.values.push_back(x);
  }
  if (v.values.empty() || text.back() == ',') {
    throw std::runtime_error(option + " " + v.key + ": expected a comma-separated list of numbers after '='");
  }
  return v;
}

void check_with(const Plan& plan) {
  std::vector<std::string> keys{plan.vary.key};
  for (const auto& w : plan.with) {
    if (std::find(keys.begin(), keys.end(), w.key) != keys.end()) {
      throw std::runtime_error("--with " + w.key + ": the key is already varied");
    }
    keys.push_back(w.key);
    if (w.values.size() != plan.vary.values.size()) {
      throw std::runtime_error("--with " + w.key + ": " + std::to_string(w.values.size()) +
                               " values, expected one per --vary value (" +
                               std::to_string(plan.vary.values.size()) + ")");
    }
  }
}

namespace {

// Case k of the plan, its scene not yet read.
Case unread_case(const Plan& plan, std::size_t k) {
  Case c;
  c.value_text = plan.vary.value_texts[k];
  c.value = plan.vary.values[k];
  c.dir = plan.out / ("case_" + plan.vary.key + "=" + c.value_text);
  return c;
}

}  // namespace

std::vector<Case> recorded_cases(const Plan& plan) {
  std::vector<Case> cases;
  for (std::size_t k = 0; k < plan.vary.values.size(); ++k) {
    Case c = unread_case(plan, k);
    if (fs::exists(c.dir / "scene.ini")) c.scene = io::read_scene((c.dir / "scene.ini").string(), {});
    cases.push_back(std::move(c));
  }
  return cases;
}

std::vector<Case> make_cases(const Plan& plan) {
  std::vector<Case> cases;
  for (std::size_t k = 0; k < plan.vary.values.size(); ++k) {
    Case c = unread_case(plan, k);
    auto overrides = plan.overrides;
    // Last: the varied keys win over --set.
    for (const auto& w : plan.with) overrides.push_back(w.key + "=" + w.value_texts[k]);
    overrides.push_back(plan.vary.key + "=" + c.value_text);
    c.scene = io::read_scene(plan.scene_path, overrides);
    cases.push_back(std::move(c));
  }
  return cases;
}

namespace {

// The run's length may change between two sweeps into one folder: finished
// cases are then lengthened, not refused.
bool sets_run_length(const std::string& override_text) {
  return run_control_kind(override_text.substr(0, override_text.find('='))) == RunControl::kLength;
}

// with_run_length = false: the form two sweeps are compared in, which also
// leaves out the scene's folder (a sweep folder moves with a clone to another
// machine; the physics is checked per case against its trajectory or carried
// checkpoint).
io::Json plan_json(const Plan& plan, bool with_run_length) {
  io::Json j;
  j["scene"] = with_run_length ? fs::absolute(plan.scene_path).string()
                               : fs::path(plan.scene_path).filename().string();
  j["key"] = plan.vary.key;
  for (const auto& v : plan.vary.value_texts) j["values"].push_back(v);
  for (const auto& w : plan.with) {  // absent without --with: older sweep folders compare equal
    io::Json one;
    one["key"] = w.key;
    for (const auto& v : w.value_texts) one["values"].push_back(v);
    j["with"].push_back(std::move(one));
  }
  j["overrides"] = io::Json::array();
  for (const auto& o : plan.overrides) {
    if (with_run_length || !sets_run_length(o)) j["overrides"].push_back(o);
  }
  return j;
}

// The plan with its values (and their companions) left out: what a sweep that
// adds values to a folder's plan must share with it.
io::Json plan_without_values(const Plan& plan) {
  Plan bare = plan;
  bare.vary.value_texts.clear();
  for (auto& w : bare.with) w.value_texts.clear();
  return plan_json(bare, false);
}

// The value texts of `now` that `old` lacks, when `now` keeps every case of
// `old` (same folder name, same companions); nullopt when it does not.
std::optional<std::vector<std::string>> added_values(const Plan& old, const Plan& now) {
  if (plan_without_values(old).dump() != plan_without_values(now).dump()) return std::nullopt;
  const auto companions = [](const Plan& p, std::size_t k) {
    std::vector<std::string> texts;
    for (const auto& w : p.with) texts.push_back(w.value_texts[k]);
    return texts;
  };
  const auto& now_texts = now.vary.value_texts;
  for (std::size_t k = 0; k < old.vary.value_texts.size(); ++k) {
    const auto it = std::find(now_texts.begin(), now_texts.end(), old.vary.value_texts[k]);
    if (it == now_texts.end() || companions(now, it - now_texts.begin()) != companions(old, k))
      return std::nullopt;
  }
  std::vector<std::string> added;
  for (const auto& v : now_texts) {
    if (std::find(old.vary.value_texts.begin(), old.vary.value_texts.end(), v) == old.vary.value_texts.end())
      added.push_back(v);
  }
  return added;
}

}  // namespace

std::vector<std::string> write_plan(const Plan& plan) {
  const fs::path path = plan.out / "sweep.json";
  std::vector<std::string> added;
  if (fs::exists(path)) {
    Plan old = read_plan(plan.out);
    old.out = plan.out;
    const auto extension = added_values(old, plan);
    if (!extension) {
      throw std::runtime_error(
          path.string() +
          " holds another sweep (scene, --vary or --set differ: --vary may gain values, and only " +
          run_control_key_list(RunControl::kLength, " and ") + " may change); use a new --out folder");
    }
    added = *extension;
  }
  fs::create_directories(plan.out);
  write_text(path, plan_json(plan, true).dump());
  return added;
}

Plan read_plan(const fs::path& out) {
  const fs::path path = out / "sweep.json";
  if (!fs::exists(path))
    throw std::runtime_error(path.string() + ": not found (not a powderflow sweep folder?)");
  const io::Json j = io::Json::parse(read_text(path), path.string());
  const auto field = [&](const char* key) -> const io::Json& {
    const io::Json* v = j.find(key);
    if (v == nullptr)
      throw std::runtime_error(path.string() + ": no \"" + key + "\" (not written by powderflow sweep?)");
    return *v;
  };
  Plan plan;
  plan.out = out;
  plan.scene_path = field("scene").as_string();
  std::string vary = field("key").as_string() + "=";
  for (const auto& v : field("values").as_array()) vary += v.as_string() + ",";
  vary.pop_back();
  plan.vary = parse_vary(vary);
  if (const io::Json* with = j.find("with")) {
    for (const auto& w : with->as_array()) {
      const io::Json* key = w.find("key");
      const io::Json* values = w.find("values");
      if (key == nullptr || values == nullptr)
        throw std::runtime_error(path.string() + ": a \"with\" entry without \"key\" and \"values\"");
      std::string text = key->as_string() + "=";
      for (const auto& v : values->as_array()) text += v.as_string() + ",";
      text.pop_back();
      plan.with.push_back(parse_vary(text, "--with", false));
    }
  }
  check_with(plan);
  for (const auto& o : field("overrides").as_array()) plan.overrides.push_back(o.as_string());
  return plan;
}

void log_line(const fs::path& out, const std::string& message) {
  static std::mutex mutex;  // cases side by side (--jobs) share the log
  std::lock_guard lock(mutex);
  const std::string line = utc_now() + " " + message;
  std::ofstream(out / "sweep.log", std::ios::app) << line << "\n";
  std::cerr << "sweep: " << line << "\n";
}

namespace {

// One case: run (or continue, or skip when finished) and analyse it. Returns
// false when `stop` ended its run early (at a frame, with a checkpoint): then
// it is not analysed.
bool run_case(const Plan& plan, const Case& c, int threads, int jobs, const std::atomic<bool>* stop,
              const std::vector<std::string>& continue_set) {
  const std::string name = c.dir.filename().string();
  fs::create_directories(c.dir);
  write_text(c.dir / "scene.ini", io::to_ini(c.scene));
  const fs::path traj = c.dir / "run.h5";
  TrajectoryInfo before = inspect_trajectory(traj, c.scene);
  read_wall(c, io::Json{});  // a bad record is an error now, not after hours of running
  record_killed_run(plan, c, traj);
  if (before.state == TrajectoryState::kComplete && analysed(c)) {
    log_line(plan.out, name + ": skipped (finished: trajectory complete, analysis present)");
    return true;
  }
  // No trajectory on this machine, but a carried checkpoint: continue from it
  // into a new segment (or, if it is already the end, only merge).
  const bool from_carry =
      (before.state == TrajectoryState::kMissing || before.state == TrajectoryState::kUnusable) &&
      fs::exists(carried_checkpoint(c));
  if (from_carry) {
    const TrajectoryInfo carried = inspect_trajectory(carried_checkpoint(c), c.scene);
    if (carried.state == TrajectoryState::kComplete) {
      if (!analysed(c)) {
        if (carried_segments(c).empty()) {
          throw std::runtime_error(
              carried_checkpoint(c).string() +
              ": the carried run is complete but no segment analysis was carried with it");
        }
        merge_segments_into(c);
        // Segments are analysed only inside the steady window: the carried
        // checkpoint records when it started.
        const std::optional<double> steady =
            io::H5mdReader(carried_checkpoint(c).string()).steady_state_time();
        io::Json run = io::Json::object();
        run["action"] = "carried: its segments merged, no run here";
        write_case_info(c, plan, std::move(run), steady.has_value(), steady.value_or(NAN),
                        "steady state recorded by the engine; merged from " +
                            std::to_string(carried_segments(c).size()) + " carried segment(s)");
        log_line(plan.out, name + ": analysed (merged its carried segments)");
      } else {
        log_line(plan.out, name + ": skipped (finished: carried to t = " + number_text(carried.last_time) +
                               " tau, analysis present)");
      }
      return true;
    }
    if (carried.state != TrajectoryState::kContinuable) {
      // The reader's own message says why (not HDF5, not a trajectory, ...).
      try {
        io::H5mdReader unreadable(carried_checkpoint(c).string());
      } catch (const std::exception& e) {
        throw std::runtime_error(std::string("carried checkpoint unreadable: ") + e.what());
      }
      throw std::runtime_error(carried_checkpoint(c).string() + ": holds no checkpoint to continue from");
    }
    before = carried;
  }
  io::Json run = io::Json::object();
  if (before.state != TrajectoryState::kComplete) {
    sim::RunOptions options;
    options.output = traj.string();
    options.progress = progress_printer(name);
    options.stop = stop;
    const auto t0 = std::chrono::steady_clock::now();
    const PauseMeter pauses([&plan, name](double paused) {
      log_line(plan.out,
               name + ": " + kPauseLine + number_text(std::round(paused)) + " s, not counted in the pace");
    });
    double t_start = before.last_time;
    sim::RunSummary s;
    // The case's length and stability checks, not the stored ones: a longer
    // window lengthens the run, and a --continue-set of an earlier continuation
    // does not stick. Then this one's --continue-set.
    std::vector<std::string> restart = run_control_of(c.scene);
    restart.insert(restart.end(), continue_set.begin(), continue_set.end());
    std::string with_set;
    for (const auto& o : continue_set) with_set += (with_set.empty() ? " with --continue-set " : ", ") + o;
    // What this run used: nothing when it starts from t = 0.
    const std::vector<std::string> used = from_carry || before.state == TrajectoryState::kContinuable
                                              ? continue_set
                                              : std::vector<std::string>{};
    for (const auto& o : used) run["continue_set"].push_back(o);
    try {
      if (from_carry) {
        log_line(plan.out, name + ": continuing from carry/checkpoint.h5 (t = " +
                               number_text(before.last_time) + " tau) into a new run.h5" + with_set);
        options.restart_overrides = restart;
        options.overwrite = true;  // none, or a segment killed before its first flush
        s = sim::continue_chute_into(carried_checkpoint(c).string(), options);
        run["action"] = "continued from the carried checkpoint";
      } else if (before.state == TrajectoryState::kContinuable) {
        // Its frames may run past the checkpoint (a kill between the two): name the checkpoint's time.
        const double t_checkpoint = io::H5mdReader(traj.string()).read_checkpoint().frame.time;
        log_line(plan.out, name + ": continuing from its checkpoint (t = " + number_text(t_checkpoint) +
                               " tau; frames written to t = " + number_text(before.last_time) + " tau)" +
                               with_set);
        t_start = t_checkpoint;
        options.restart_overrides = restart;
        s = sim::continue_chute(traj.string(), options);
        run["action"] = "continued";
      } else {
        // A run from the start has no earlier stop to get past: the plan's scene, whole.
        if (!continue_set.empty())
          log_line(plan.out,
                   name + ": --continue-set not used (it applies to continuations; this case starts)");
        log_line(plan.out, name + ": running");
        t_start = 0.0;
        options.overwrite = true;  // a missing file, or one killed before its first checkpoint
        s = sim::run_chute(c.scene, options);
        run["action"] = "ran";
      }
    } catch (const sim::StabilityError& e) {
      // Its frames are flushed to the stop; its time is the case's (the error is logged by run_cases).
      record_run(c, t_start, inspect_trajectory(traj, c.scene).last_time, seconds_since(t0), pauses.seconds(),
                 threads, jobs, "failed (stability stop)", used);
      // The same command would stop at the same step again.
      throw std::runtime_error(std::string(e.what()) +
                               " In this sweep: --park, then the same command with --continue-set "
                               "run.max_overlap=X continues the case past it (docs/sweep.md \"Stability "
                               "stops\").");
    }
    const double seconds = seconds_since(t0), paused = pauses.seconds();
    const std::string paused_text =
        paused > 0.0 ? ", " + number_text(std::round(paused)) + " s of it " + kPausedText : "";
    if (s.stopped) {
      record_run(c, t_start, s.final_time, seconds, paused, threads, jobs, "stopped", used);
      log_line(plan.out, name + ": stopped at t = " + number_text(s.final_time) + " tau after " +
                             number_text(std::round(seconds)) + " s" + paused_text);
      return false;
    }
    record_run(c, t_start, s.final_time, seconds, paused, threads, jobs, "finished", used);
    run["wall_seconds"] = seconds;
    run["paused_seconds"] = paused;
    run["machine"] = machine_text();
    run["particle_steps_per_second"] =
        rate_without_pause(s.particle_steps_per_second, s.stepping_seconds, paused);
    run["settle_steps"] = s.settle_steps;
    run["flow_steps"] = s.flow_steps;
    log_line(plan.out, name + ": run finished in " + number_text(std::round(seconds)) + " s" + paused_text);
  } else {
    run["action"] = "trajectory already complete";
  }
  run["threads"] = threads;
  run["jobs"] = jobs;

  std::optional<double> steady_time;
  double first = 0, last = 0;
  {
    const io::H5mdReader reader(traj.string());
    steady_time = reader.steady_state_time();
    if (reader.num_frames() == 0) throw std::runtime_error(traj.string() + ": no frames");
    first = reader.times().front();
    last = reader.times().back();
  }
  const double half = 0.5 * (first + last);
  std::optional<double> from;  // unset: analyze's own rule (the recorded steady state)
  if (!steady_time) from = half;
  std::string rule =
      steady_time ? "steady state recorded by the engine" : "last half of the run (no steady state)";
  if (fs::exists(c.dir / "carry")) {
    // A carried case: this trajectory is one segment of it; the analysis merges them all.
    analyze_segment(c, traj, from);
    write_carried_checkpoint(c, traj);
    merge_segments_into(c);
    rule += "; merged from " + std::to_string(carried_segments(c).size()) + " carried segment(s)";
  } else {
    analyze_into(c, {traj.string()}, from);
  }
  write_case_info(c, plan, run, steady_time.has_value(), steady_time.value_or(half), rule);
  log_line(plan.out, name + ": analysed");
  return true;
}

}  // namespace

void check_continue_set(const std::vector<std::string>& items, const std::vector<Case>& cases) {
  for (const auto& item : items) {
    const std::string key = trim(item.substr(0, item.find('=')));
    if (item.find('=') == std::string::npos || run_control_kind(key) != RunControl::kStabilityCheck) {
      throw std::runtime_error("--continue-set " + item + ": expected KEY=VALUE with KEY " +
                               run_control_key_list(RunControl::kStabilityCheck, " or ") +
                               " (the stability checks of a continuation; a change of the physics is a "
                               "--set in a new --out folder)");
    }
  }
  for (const auto& c : cases) {
    try {
      io::parse_scene(io::to_ini(c.scene), c.dir.filename().string() + " scene", items);
    } catch (const std::exception& e) {
      throw std::runtime_error(std::string("--continue-set: ") + e.what());
    }
  }
}

std::vector<Case> select_cases(const Plan& plan, const std::vector<Case>& cases, const std::string& only) {
  const Vary wanted = parse_vary(plan.vary.key + "=" + only, "--only");
  for (std::size_t k = 0; k < wanted.values.size(); ++k) {
    if (std::find(plan.vary.values.begin(), plan.vary.values.end(), wanted.values[k]) ==
        plan.vary.values.end()) {
      std::string known;
      for (const auto& v : plan.vary.value_texts) known += (known.empty() ? "" : ",") + v;
      throw std::runtime_error("--only: " + wanted.value_texts[k] + " is not a value of --vary " +
                               plan.vary.key + "=" + known);
    }
  }
  std::vector<Case> out;
  for (const auto& c : cases) {
    if (std::find(wanted.values.begin(), wanted.values.end(), c.value) != wanted.values.end())
      out.push_back(c);
  }
  return out;
}

bool run_cases(const Plan& plan, const std::vector<Case>& cases, int threads, int jobs,
               const std::atomic<bool>* stop, const std::vector<std::string>& continue_set) {
  const std::size_t workers = std::min<std::size_t>(std::max(jobs, 1), cases.size());
  // A failed case does not stop the others (hours of independent work); the
  // failures are reported together once every case has been tried.
  std::vector<std::exception_ptr> errors(cases.size());
  std::vector<std::string> messages(cases.size());
  std::vector<char> stopped(cases.size(), 0), not_started(cases.size(), 0);
  std::atomic<std::size_t> next{0};
  auto work = [&] {
    omp_set_num_threads(threads);  // per thread: each case's engine gets `threads`
    for (std::size_t k = next++; k < cases.size(); k = next++) {
      if (stop != nullptr && stop->load()) {
        not_started[k] = 1;
        continue;
      }
      try {
        stopped[k] = run_case(plan, cases[k], threads, jobs, stop, continue_set) ? 0 : 1;
      } catch (const std::exception& e) {
        errors[k] = std::current_exception();
        messages[k] = e.what();
      } catch (...) {
        errors[k] = std::current_exception();
        messages[k] = "(not a std::exception)";
      }
      if (errors[k]) log_line(plan.out, cases[k].dir.filename().string() + ": failed: " + messages[k]);
    }
  };
  if (workers <= 1) {
    work();
  } else {
    viz::ensure_display();  // from this thread: the X server it may start lives as long as this thread
    std::vector<std::thread> pool;
    for (std::size_t w = 0; w < workers; ++w) pool.emplace_back(work);
    for (auto& t : pool) t.join();
  }
  std::vector<Case> to_park;
  std::string waiting;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    if (stopped[k]) to_park.push_back(cases[k]);
    if (not_started[k]) waiting += " " + cases[k].dir.filename().string();
  }
  if (!waiting.empty()) log_line(plan.out, "stopped before starting:" + waiting);
  // A stopped case is left as --park leaves it: portable, continued by the same command.
  park_cases(plan, to_park);
  std::vector<std::size_t> failed;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    if (errors[k]) failed.push_back(k);
  }
  if (failed.size() == 1) std::rethrow_exception(errors[failed[0]]);
  if (failed.size() > 1) {
    std::string message =
        std::to_string(failed.size()) + " of " + std::to_string(cases.size()) + " cases failed:";
    for (const std::size_t k : failed)
      message += "\n  " + cases[k].dir.filename().string() + ": " + messages[k];
    throw std::runtime_error(message);
  }
  return to_park.empty() && waiting.empty();
}

void park_cases(const Plan& plan, const std::vector<Case>& cases) {
  for (const auto& c : cases) {
    const std::string name = c.dir.filename().string();
    const fs::path traj = c.dir / "run.h5";
    const TrajectoryInfo info = inspect_trajectory(traj, c.scene);
    // A parked case is recorded under the plan it was parked with, as a run records it: a longer
    // plan than the case's last run makes it unfinished (for --interim and --status).
    if (info.state == TrajectoryState::kMissing) {
      const bool carried = fs::exists(carried_checkpoint(c));
      if (carried) write_text(c.dir / "scene.ini", io::to_ini(c.scene));
      log_line(plan.out,
               name + (carried ? ": already carried (no run.h5 here)" : ": nothing to park (no run.h5)"));
      continue;
    }
    if (info.state == TrajectoryState::kUnusable) {
      log_line(plan.out, name + ": nothing to park (run.h5 has no checkpoint yet)");
      continue;
    }
    std::optional<double> steady_time;
    double first_frame_time = 0, last_frame_time = 0, checkpoint_time = 0;
    std::int64_t first_step = 0;
    {
      const io::H5mdReader reader(traj.string());
      steady_time = reader.steady_state_time();
      if (reader.num_frames() > 0) {
        first_frame_time = reader.times().front();
        last_frame_time = reader.times().back();
        first_step = reader.steps().front();
      }
      checkpoint_time = reader.has_checkpoint() ? reader.read_checkpoint().frame.time : last_frame_time;
    }
    record_killed_run(plan, c, traj);
    fs::create_directories(c.dir / "carry");
    write_text(c.dir / "scene.ini", io::to_ini(c.scene));
    if (first_frame_time > checkpoint_time) {
      // A continuation stopped (a stability stop met again) before its first checkpoint: it
      // holds only the one it started from, already carried, and frames past it.
      const fs::path kept = unused_segment_file(c, first_step);
      fs::rename(traj, kept);
      log_line(plan.out,
               name + ": parked at t = " + number_text(checkpoint_time) +
                   " tau: nothing new to carry (run.h5 stopped before its first checkpoint); run.h5 "
                   "renamed " +
                   kept.filename().string() + " (may be deleted)");
      continue;
    }
    // Only frames of the averaging window are worth carrying as an analysis.
    // Frames past the checkpoint (a kill or a stability stop between the two) are
    // written again by the continuation: this segment's analysis ends at the checkpoint.
    const bool has_window = steady_time && checkpoint_time >= *steady_time;
    if (has_window)
      analyze_segment(
          c, traj, std::nullopt,
          last_frame_time > checkpoint_time ? std::optional<double>(checkpoint_time) : std::nullopt);
    write_carried_checkpoint(c, traj);
    // The checkpoint's time, which the last frame's may pass (a kill or a stability stop between the two).
    const double t_carried = io::H5mdReader(carried_checkpoint(c).string()).times().back();
    std::string what = "parked at t = " + number_text(t_carried) + " tau: carry/checkpoint.h5" +
                       (has_window ? " and this segment's analysis" : " (no steady window yet: no analysis)");
    if (info.state == TrajectoryState::kContinuable) {
      // The next sweep continues from carry/checkpoint.h5 into a new run.h5,
      // here or on another machine; this file is not needed any more.
      const fs::path kept = unused_segment_file(c, first_step);
      fs::rename(traj, kept);
      what += "; run.h5 renamed " + kept.filename().string() + " (may be deleted)";
    } else {
      what += " (finished; run.h5 kept)";
    }
    log_line(plan.out, name + ": " + what + "; commit " + name + "/carry, scene.ini and wall.json");
  }
}

namespace {

std::string short_number(double x, int digits = 4) {
  std::ostringstream s;
  s.precision(digits);
  s << x;
  return s.str();
}

std::string with_error(const Estimate& e) {
  return short_number(e.mean) + " ± " + short_number(e.err, 2) +
         (e.no_plateau ? " (no block plateau: the error is a lower bound)" : "");
}

// "steady from T tau" as recorded in `file` (a trajectory or a carried checkpoint).
std::string steady_text(const fs::path& file) {
  try {
    const std::optional<double> t = io::H5mdReader(file.string()).steady_state_time();
    return t ? "steady from " + short_number(*t, 6) + " tau" : "no steady state recorded";
  } catch (const std::exception&) {
    return "unreadable now";
  }
}

// Where one case stands, from its files alone.
std::string case_state(const Case& c) {
  const fs::path traj = c.dir / "run.h5";
  const TrajectoryInfo run = inspect_trajectory(traj, c.scene);
  const std::size_t n = carried_segments(c).size();
  const std::string segments = std::to_string(n) + (n == 1 ? " segment analysis" : " segment analyses");
  // A carried case: run.h5 here is its latest segment (analysed as one once finished).
  const std::string at = run.state == TrajectoryState::kMissing
                             ? ""
                             : short_number(run.last_time, 6) + " tau" +
                                   (fs::exists(c.dir / "carry") ? " (carried: " + segments + ")" : "");
  switch (run.state) {
    case TrajectoryState::kComplete:
      return (analysed(c) ? "finished: run.h5 to t = " : "run.h5 complete to t = ") + at +
             (analysed(c) ? "" : ", not analysed yet") + "; " + steady_text(traj);
    case TrajectoryState::kContinuable:
      return "in progress or stopped: run.h5 to t = " + at + "; " + steady_text(traj);
    case TrajectoryState::kUnusable:
      return "run.h5 without a checkpoint yet (being filled, or killed before its first flush: reruns)";
    case TrajectoryState::kMissing:
      break;
  }
  if (!fs::exists(carried_checkpoint(c))) {
    if (analysed(c)) return "analysed (no trajectory here)";
    if (fs::exists(c.dir / "in.scene")) return "LIGGGHTS deck exported (run it, then --ingest DIR)";
    return "not started";
  }
  const TrajectoryInfo carried = inspect_trajectory(carried_checkpoint(c), c.scene);
  if (carried.state == TrajectoryState::kComplete) {
    return (analysed(c) ? "finished: carried to t = " : "carried to its end, t = ") +
           short_number(carried.last_time, 6) + " tau (" + segments + "); " +
           steady_text(carried_checkpoint(c));
  }
  return "carried at t = " + short_number(carried.last_time, 6) + " tau (" + segments +
         "; the sweep command continues it); " + steady_text(carried_checkpoint(c));
}

// Where a case's run ends: its window (the recorded steady state +
// run.after_steady) or run.duration, whichever comes first.
double run_end(const io::Scene& scene, std::optional<double> steady) {
  if (steady && scene.after_steady > 0.0) return std::min(scene.duration, *steady + scene.after_steady);
  return scene.duration;
}

std::string duration_text(double seconds) {
  if (seconds < 5400.0) return short_number(std::max(1.0, std::round(seconds / 60.0)), 3) + " min";
  return short_number(seconds / 3600.0, 2) + " h";
}

// For a case not finished: how much flow is left to the end of its window and,
// from sweep.log, how long that takes at the pace of its last (or current) run.
std::optional<std::string> remaining_text(const Plan& plan, const Case& c) {
  const fs::path traj = c.dir / "run.h5";
  const TrajectoryInfo run = inspect_trajectory(traj, c.scene);
  fs::path file = traj;
  double t_now = run.last_time;
  if (run.state != TrajectoryState::kContinuable) {
    if (run.state != TrajectoryState::kMissing || !fs::exists(carried_checkpoint(c))) return std::nullopt;
    file = carried_checkpoint(c);
    const TrajectoryInfo carried = inspect_trajectory(file, c.scene);
    if (carried.state != TrajectoryState::kContinuable) return std::nullopt;
    t_now = carried.last_time;
  }
  const std::optional<double> steady = io::H5mdReader(file.string()).steady_state_time();
  const double after = c.scene.after_steady, t_end = run_end(c.scene, steady);
  std::string end = "run.duration";
  if (t_end < c.scene.duration) {
    end = "steady from " + short_number(*steady, 6) + " + run.after_steady " + short_number(after, 6);
  } else if (!steady && after > 0.0) {
    end = "run.duration; sooner once steady: the window is run.after_steady " + short_number(after, 6) +
          " tau from the steady state";
  }
  std::string text = "to go: " + short_number(t_end - t_now, 4) +
                     " tau of flow, to t = " + short_number(t_end, 6) + " tau (" + end + ")";
  const auto logged = last_logged_run(plan.out / "sweep.log", c.dir.filename().string());
  if (!logged) return text + "; no run of it in sweep.log to time it by";
  double tau = NAN, seconds = NAN;
  std::string which;
  if (run.state == TrajectoryState::kContinuable && !logged->seconds) {
    // Running, or killed without a stop line: up to run.h5's last write.
    struct stat st {};
    if (stat(traj.c_str(), &st) == 0) {
      tau = t_now - logged->from_time;
      seconds = std::difftime(st.st_mtime, logged->started) - logged->paused;
      which = "this run so far";
    }
  } else if (run.state != TrajectoryState::kContinuable && logged->seconds) {
    tau = *logged->to_time - logged->from_time;
    seconds = *logged->seconds;
    which = "its last run";
  }
  if (!(tau > 0.0 && seconds > 0.0)) return text;
  const double pace = seconds / tau;
  return text + "; " + which + " (sweep.log): " + short_number(logged->from_time, 6) + " -> " +
         short_number(logged->from_time + tau, 6) + " tau in " + short_number(std::round(seconds), 6) + " s" +
         (logged->with_filling ? " with the filling" : "") + ", " + short_number(pace, 3) +
         " s per tau: about " + duration_text(pace * (t_end - t_now)) + " more at that pace";
}

// The case's analysis (or, carried and not finished, its last segment's), or none.
std::optional<std::pair<io::Json, std::string>> latest_analysis(const Case& c) {
  fs::path summary = c.dir / "analysis" / "summary.json";
  std::string what = "analysis";
  if (!fs::exists(summary)) {
    const auto segments = carried_segments(c);
    if (segments.empty() || !fs::exists(segments.back() / "summary.json")) return std::nullopt;
    summary = segments.back() / "summary.json";
    what = "last segment " + segments.back().filename().string();
  }
  return std::pair{io::Json::parse(read_text(summary), summary.string()), what};
}

}  // namespace

void print_status(const Plan& plan, const std::vector<Case>& cases, std::ostream& out) {
  std::string values;
  for (const auto& v : plan.vary.value_texts) values += (values.empty() ? "" : ",") + v;
  out << plan.out.string() << ": " << plan.vary.key << " = " << values << " (scene " << plan.scene_path
      << ", " << plan.overrides.size() << " --set)\n";
  Estimate reference;
  std::size_t finished = 0;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const Case& c = cases[k];
    std::string state;
    try {
      state = case_state(c);
    } catch (const std::exception& e) {
      state = std::string("refused: ") + e.what();
    }
    if (state.rfind("finished", 0) == 0) ++finished;
    out << "  " << c.dir.filename().string() << ": " << state << "\n";
    try {
      if (const auto to_go = remaining_text(plan, c)) out << "      " << *to_go << "\n";
      if (fs::exists(wall_record(c))) {
        const WallRecord w = read_wall(c, io::Json{});
        out << "      wall time of its recorded runs (wall.json): " << short_number(w.seconds / 3600, 3)
            << " h over " << w.runs << (w.runs == 1 ? " run" : " runs");
        if (w.paused_seconds > 0)
          out << ", not counting " << short_number(w.paused_seconds / 3600, 3) << " h paused";
        out << "\n";
      }
    } catch (const std::exception&) {
      // Unreadable files: the state line above already says what is wrong.
    }
    const auto analysis = latest_analysis(c);
    if (!analysis) continue;
    const io::Json& j = analysis->first;
    const Estimate q = estimate(j, {"flow", "flow_rate_bulk"});
    if (k == 0) reference = q;
    out << "      " << analysis->second << " over " << short_number(number_at(j, {"window", "from_time"}), 6)
        << "–" << short_number(number_at(j, {"window", "to_time"}), 6) << " tau: <Q_p> = " << with_error(q);
    if (k > 0 && std::isfinite(reference.mean) && std::isfinite(q.mean)) {
      const double r = q.mean / reference.mean;
      out << " = "
          << with_error({r, r * std::hypot(q.err / q.mean, reference.err / reference.mean),
                         q.no_plateau || reference.no_plateau})
          << " x the first case's";
    }
    const Estimate a = {number_at(j, {"flow", "acceleration_bulk", "slope"}),
                        number_at(j, {"flow", "acceleration_bulk", "std_error"})};
    if (std::isfinite(a.mean)) out << ", bulk acceleration " << with_error(a) << " d_p/tau^2";
    out << "\n";
  }
  out << finished << " of " << cases.size() << " cases finished; ";
  if (!fs::exists(plan.out / "report.html"))
    out << "no report yet\n";
  else if (finished < cases.size())  // values added, or a case lengthened, since it was written
    out << "an earlier report: " << (plan.out / "report.html").string()
        << " (rewritten once every case is finished)\n";
  else
    out << "report: " << (plan.out / "report.html").string() << "\n";
  if (fs::exists(plan.out / "interim" / "report.html"))
    out << "interim report (as the folder stood when it was written; --interim DIR rewrites it): "
        << (plan.out / "interim" / "report.html").string() << "\n";
}

void export_liggghts_cases(const Plan& plan, const std::vector<Case>& cases) {
  std::string names;
  for (const auto& c : cases) {
    const std::string name = c.dir.filename().string();
    names += " " + name;
    fs::create_directories(c.dir);
    write_text(c.dir / "scene.ini", io::to_ini(c.scene));
    const fs::path deck = c.dir / "in.scene";
    if (fs::exists(deck) && fs::exists(c.dir / io::LiggghtsDeckOptions{}.data_file)) {
      log_line(plan.out, name + ": skipped (LIGGGHTS deck present)");
      continue;
    }
    const io::Frame initial = settled_initial_state(c.scene, true);
    // Written to a temporary name first: a kill leaves no deck that looks finished.
    io::write_liggghts_deck(c.scene, initial, (c.dir / "in.scene.partial").string(),
                            io::LiggghtsDeckOptions{}, true);
    fs::rename(c.dir / "in.scene.partial", deck);
    log_line(plan.out,
             name + ": LIGGGHTS deck written (" + std::to_string(initial.particles.size()) + " particles)");
  }
  const std::size_t n = cases.size();
  write_text(plan.out / "slurm_array.sh",
             "#!/bin/bash\n"
             "# One Slurm array task per sweep case: sbatch slurm_array.sh (from this folder).\n"
             "#SBATCH --job-name=powderflow-sweep\n"
             "#SBATCH --array=0-" +
                 std::to_string(n - 1) +
                 "\n"
                 "#SBATCH --ntasks=4\n"
                 "#SBATCH --time=48:00:00\n"
                 "#SBATCH --output=slurm-%A_%a.out\n"
                 "set -e\n"
                 "cases=(" +
                 names +
                 " )\n"
                 "cd \"${SLURM_SUBMIT_DIR:-$(dirname \"$0\")}/${cases[$SLURM_ARRAY_TASK_ID]}\"\n"
                 "srun liggghts -in in.scene > liggghts.log\n");
  write_text(plan.out / "run_all.sh",
             "#!/bin/sh\n"
             "# Every sweep case with LIGGGHTS under MPI, one after another.\n"
             "# NP=4 sh run_all.sh; as root: MPIRUN='mpirun --allow-run-as-root' sh run_all.sh\n"
             "# Then: powderflow sweep --ingest .\n"
             "set -e\n"
             "cd \"$(dirname \"$0\")\"\n"
             "for c in" +
                 names +
                 "; do\n"
                 "  (cd \"$c\" && ${MPIRUN:-mpirun} -np ${NP:-2} liggghts -in in.scene > liggghts.log)\n"
                 "done\n");
  fs::permissions(plan.out / "slurm_array.sh", fs::perms::owner_exec | fs::perms::group_exec,
                  fs::perm_options::add);
  fs::permissions(plan.out / "run_all.sh", fs::perms::owner_exec | fs::perms::group_exec,
                  fs::perm_options::add);
  log_line(plan.out, "wrote slurm_array.sh (--array=0-" + std::to_string(n - 1) + ") and run_all.sh");
}

void ingest_liggghts_cases(const Plan& plan, const std::vector<Case>& cases) {
  for (const auto& c : cases) {
    const std::string name = c.dir.filename().string();
    if (!fs::exists(c.dir / "scene.ini")) {
      throw std::runtime_error((c.dir / "scene.ini").string() +
                               ": not found (export the cases first: powderflow sweep SCENE --vary ... "
                               "--out DIR --liggghts)");
    }
    const fs::path dump = c.dir / io::LiggghtsDeckOptions{}.dump_file;
    if (!fs::exists(dump)) {
      throw std::runtime_error(dump.string() + ": no LIGGGHTS dump (run run_all.sh or slurm_array.sh first)");
    }
    // The scene's steady-state rule, as the engine would have applied it.
    const std::vector<std::string> args = {dump.string(),
                                           "--species-map",
                                           "1=bulk,2=lubricant,3=bed",
                                           "--dt",
                                           number_text(c.scene.time_step),
                                           "--steady-window",
                                           number_text(c.scene.steady_window),
                                           "--steady-tolerance",
                                           number_text(c.scene.steady_tolerance),
                                           "--steady-blocks",
                                           std::to_string(c.scene.steady_blocks)};
    io::Json run;
    run["action"] = "LIGGGHTS dump ingested";
    // LIGGGHTS records no steady-state time: analyze detects it from the
    // kinetic energy; without one, the last half of the run (dump times are
    // step * dt from the deck's start).
    try {
      analyze_into(c, args, std::nullopt);
      write_case_info(c, plan, run, true, NAN, "steady state detected from the kinetic energy");
    } catch (const std::runtime_error& e) {
      if (std::string(e.what()).find("no steady state") == std::string::npos) throw;
      const double half = 0.5 * c.scene.duration;
      analyze_into(c, args, half);
      write_case_info(c, plan, run, false, half, "last half of the run (no steady state)");
    }
    log_line(plan.out, name + ": LIGGGHTS dump analysed");
  }
}

WallRecord& WallRecord::operator+=(const WallRecord& other) {
  seconds += other.seconds;
  paused_seconds += other.paused_seconds;
  runs += other.runs;
  runs_without_machine += other.runs_without_machine;
  for (const auto& m : other.machines) add_machine(*this, m);
  return *this;
}

CaseResult load_result(const Case& c) {
  const fs::path summary = c.dir / "analysis" / "summary.json", info = c.dir / "case.json";
  if (!fs::exists(summary) || !fs::exists(info)) {
    throw std::runtime_error(c.dir.string() + ": not analysed yet (no analysis/summary.json or case.json)");
  }
  CaseResult r;
  r.c = &c;
  r.analysis_dir = summary.parent_path();
  r.summary = io::Json::parse(read_text(summary), summary.string());
  r.case_info = io::Json::parse(read_text(info), info.string());
  const io::Json* w = r.case_info.find("window");
  const io::Json* steady = w ? w->find("steady") : nullptr;
  r.steady = steady && steady->is_bool() && steady->as_bool();
  r.wall = read_wall(c, r.case_info);
  return r;
}

namespace {

// Why an interim report has no numbers for this case (it has no analysis and no carried segment).
std::string left_out_reason(const Case& c) {
  if (!fs::exists(c.dir / "scene.ini")) return "not started (no scene.ini)";
  if (fs::exists(c.dir / "run.h5")) {
    switch (inspect_trajectory(c.dir / "run.h5", c.scene).state) {
      case TrajectoryState::kComplete:
        return "run.h5 complete, not analysed yet (the sweep command analyses it)";
      case TrajectoryState::kContinuable:
        return "in progress or stopped, before any carried segment analysis";
      default:
        return "run.h5 without a checkpoint yet";
    }
  }
  if (fs::exists(carried_checkpoint(c))) {
    return "carried at t = " +
           short_number(io::H5mdReader(carried_checkpoint(c).string()).times().back(), 6) +
           " tau before its averaging window (no segment analysis)";
  }
  if (fs::exists(c.dir / "in.scene")) return "LIGGGHTS deck exported, not ingested";
  return "not started";
}

// Finished: analysed, and its trajectory (here, or carried) reaches the run's end; an analysis
// with neither (ingested LIGGGHTS dumps, or only analysis/ copied) is taken as it is.
bool finished_for_report(const Case& c) {
  if (!analysed(c)) return false;
  for (const fs::path& traj : {c.dir / "run.h5", carried_checkpoint(c)}) {
    if (fs::exists(traj)) return inspect_trajectory(traj, c.scene).state == TrajectoryState::kComplete;
  }
  return true;
}

}  // namespace

std::vector<CaseResult> interim_results(const std::vector<Case>& cases, const fs::path& work,
                                        std::vector<std::string>& left_out) {
  std::vector<CaseResult> results;
  for (const auto& c : cases) {
    const std::string name = c.dir.filename().string();
    if (fs::exists(c.dir / "scene.ini") && finished_for_report(c)) {
      results.push_back(load_result(c));
      continue;
    }
    const auto segments = carried_segments(c);
    if (segments.empty() || !fs::exists(c.dir / "scene.ini")) {
      left_out.push_back(name + " (" + left_out_reason(c) + ")");
      continue;
    }
    const fs::path final_dir = work / name;
    merge_segments_to(c, final_dir);

    CaseResult r;
    r.c = &c;
    r.analysis_dir = final_dir;
    r.summary = io::Json::parse(read_text(final_dir / "summary.json"), (final_dir / "summary.json").string());
    const double t_segments = number_at(r.summary, {"window", "to_time"});
    const std::string segments_text =
        ", " + std::to_string(segments.size()) + (segments.size() == 1 ? " segment" : " segments");
    r.interim = "carried to " + short_number(t_segments, 5) + " τ" + segments_text;
    // Segments are analysed only once the engine has recorded the steady state.
    r.steady = true;
    if (fs::exists(carried_checkpoint(c))) {
      const io::H5mdReader checkpoint(carried_checkpoint(c).string());
      r.steady = checkpoint.steady_state_time().has_value();
      r.interim = "carried to " + short_number(t_segments, 5) + " τ of its run's " +
                  short_number(run_end(c.scene, checkpoint.steady_state_time()), 5) + " τ" + segments_text;
      // A checkpoint parked before its segment's analysis could be written lies beyond it.
      const double t_checkpoint = checkpoint.times().back();
      if (std::abs(t_checkpoint - t_segments) > 0.5 * c.scene.output_interval)
        r.interim += "; carried checkpoint (snapshot) at " + short_number(t_checkpoint, 5) + " τ";
    }
    if (fs::exists(c.dir / "run.h5")) r.interim += "; its run.h5 here is not included";
    r.case_info["run"]["action"] = std::string("interim: carried segments merged");
    r.case_info["window"]["steady"] = r.steady;
    r.case_info["window"]["rule"] = std::string("recorded steady state (carried segments)");
    r.wall = read_wall(c, r.case_info);
    results.push_back(std::move(r));
  }
  return results;
}

}  // namespace powderflow::apps::sweep
