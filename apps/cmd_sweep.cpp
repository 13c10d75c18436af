// powderflow sweep: one scene, one key varied; every case run (resumable),
// analysed and gathered into report.html / report.md. Layout: apps/sweep/sweep.h.
#include <boost/program_options.hpp>
#include <filesystem>
#include <iostream>
#include <thread>

#include "apps/command_line.h"
#include "apps/commands.h"
#include "apps/stop_signal.h"
#include "apps/sweep/report.h"
#include "apps/sweep/sweep.h"
#include "io/shell_word.h"

namespace po = boost::program_options;

namespace powderflow::apps {

// What a parked case needs to continue elsewhere and keep its wall-time record.
constexpr const char* kParkedFiles = "/case_*/carry, scene.ini, case.json, wall.json and analysis/;\n";

int cmd_sweep(const Args& args) {
  po::options_description opts(
      "powderflow sweep SCENE.ini --vary KEY=v1,v2,... [--with KEY2=w1,w2,...] --out DIR\n"
      "  [--set key=value ...] [--threads N] [--jobs J] [--only v1,v2] [--continue-set run.max_overlap=X]\n"
      "powderflow sweep SCENE.ini --vary KEY=v1,v2,... --out DIR --liggghts   (LIGGGHTS decks + Slurm/mpirun "
      "scripts)\n"
      "powderflow sweep --ingest DIR   (analyse the LIGGGHTS dumps of a --liggghts sweep, write the report)\n"
      "powderflow sweep --status DIR   (where each case stands; runs and writes nothing)\n"
      "powderflow sweep --interim DIR  (report of an unfinished sweep, carried cases as merged so far, in\n"
      "  DIR/interim/; runs nothing, safe beside a running sweep)\n"
      "powderflow sweep SCENE.ini --vary ... --out DIR --park   (after a sweep was killed: carry its\n"
      "  cases to the next session or machine in DIR/case_*/carry, a few MB per case)\n"
      "SIGINT or SIGTERM stops the running cases at their next frame and parks them (the same carry);\n"
      "A rerun with the same arguments skips finished cases and continues an interrupted one;\n"
      "a rerun with more --vary values adds their cases to the sweep");
  std::string scene_path, vary, out, ingest, status, interim, only;
  std::vector<std::string> overrides, with, continue_set;
  int threads = 1, jobs = 1;
  opts.add_options()("help,h", "this help")("scene", po::value(&scene_path), "scene file")(
      "vary", po::value(&vary), "scene key and values, e.g. lubricant.number_ratio=0,100,300")(
      "with", po::value(&with)->composing(),
      "a key set alongside --vary, one value per case, e.g. cohesion.lubricant-bed=8e4,1e5 with --vary "
      "cohesion.bulk-lubricant=8e4,1e5")("out,o", po::value(&out), "sweep folder")(
      "set", po::value(&overrides)->composing(), "override a scene key in every case")(
      "continue-set", po::value(&continue_set)->composing(),
      "run.max_overlap=X or run.check_every=N for the cases continued from a checkpoint this time, to get "
      "past a stability stop (not kept: the next continuation uses the plan's)")(
      "threads", po::value(&threads)->default_value(1), "OpenMP threads per case")(
      "jobs", po::value(&jobs)->default_value(1),
      "cases run side by side (each with --threads threads; results do not depend on it)")(
      "liggghts", "export every case as a LIGGGHTS deck (settled in our engine) instead of running it")(
      "ingest", po::value(&ingest), "sweep folder made with --liggghts whose dumps to analyse")(
      "status", po::value(&status), "sweep folder whose cases' state to print")(
      "interim", po::value(&interim), "sweep folder to report as it stands (into DIR/interim/)")(
      "park", "stop point: write each case's checkpoint and segment analysis into case/carry (no run)")(
      "only", po::value(&only),
      "run only these values of --vary this time, e.g. 100,300 (the others keep their state; the report "
      "waits until every case is finished)");
  const auto parsed = parse_options(args, opts, "scene", 1);
  if (!parsed) return 0;
  const po::variables_map& vm = *parsed;
  if (threads < 1) throw std::runtime_error("--threads must be >= 1, got " + std::to_string(threads));
  if (jobs < 1) throw std::runtime_error("--jobs must be >= 1, got " + std::to_string(jobs));
  if (const unsigned cores = std::thread::hardware_concurrency();
      cores > 0 && jobs * threads > static_cast<int>(cores)) {
    std::cerr << "sweep: note: --jobs " << jobs << " x --threads " << threads << " = " << jobs * threads
              << " threads on " << cores << " cores: the cases will share them (docs/sweep.md)\n";
  }

  sweep::Plan plan;
  const std::string reader = !ingest.empty() ? "--ingest" : !status.empty() ? "--status" : "--interim";
  const std::string& read_dir = !ingest.empty() ? ingest : !status.empty() ? status : interim;
  if (!ingest.empty() + !status.empty() + !interim.empty() > 1)
    throw std::runtime_error("give one of --ingest DIR, --status DIR and --interim DIR");
  if (!read_dir.empty()) {
    if (!scene_path.empty() || !vary.empty() || !with.empty() || !out.empty() || !overrides.empty()) {
      throw std::runtime_error(
          reader + " DIR reads the plan from DIR/sweep.json: give no scene, --vary, --with, --out or --set");
    }
    plan = sweep::read_plan(read_dir);
  } else {
    if (scene_path.empty()) throw std::runtime_error("expected a scene file (see --help)");
    if (vary.empty()) throw std::runtime_error("expected --vary KEY=v1,v2,... (see --help)");
    if (out.empty()) throw std::runtime_error("expected --out DIR (see --help)");
    plan.scene_path = scene_path;
    plan.vary = sweep::parse_vary(vary);
    for (const auto& w : with) plan.with.push_back(sweep::parse_vary(w, "--with", false));
    sweep::check_with(plan);
    plan.overrides = overrides;
    plan.out = out;
  }
  if (!status.empty() || !interim.empty()) {
    if (!only.empty() || !continue_set.empty() || vm.count("park") || vm.count("liggghts"))
      throw std::runtime_error(
          reader + " runs nothing: it does not go with --only, --continue-set, --park or --liggghts");
    // The plan names its scene by an absolute path: from another clone, the cases' own scene.ini.
    // The report describes the cases as they ran: always their scene.ini.
    const auto cases = std::filesystem::exists(plan.scene_path) && interim.empty()
                           ? sweep::make_cases(plan)
                           : sweep::recorded_cases(plan);
    if (!status.empty()) {
      sweep::print_status(plan, cases, std::cout);
      return 0;
    }
    const auto dir = sweep::write_interim_report(plan, cases, std::cout);
    std::cout << "interim report: " << (dir / "report.html").string() << " and "
              << (dir / "report.md").string() << "\n";
    return 0;
  }
  // make_cases validates every case's scene before any work. --ingest reads the
  // cases as exported instead: the plan names its scene by a path on the
  // machine that exported the decks, and the folder may come back from another.
  const auto cases = ingest.empty() ? sweep::make_cases(plan) : sweep::recorded_cases(plan);
  if (!continue_set.empty()) {
    if (!ingest.empty() || vm.count("park") || vm.count("liggghts"))
      throw std::runtime_error(
          "--continue-set applies to the cases a sweep continues: it does not go with --ingest, --park or "
          "--liggghts");
    sweep::check_continue_set(continue_set, cases);
  }
  std::vector<sweep::Case> selected = cases;
  if (!only.empty()) {
    if (!ingest.empty() || vm.count("park") || vm.count("liggghts")) {
      throw std::runtime_error(
          "--only selects cases to run: it does not go with --ingest, --park or --liggghts");
    }
    selected = sweep::select_cases(plan, cases, only);
  }
  if (!ingest.empty()) {
    sweep::ingest_liggghts_cases(plan, cases);
  } else {
    const auto added = sweep::write_plan(plan);
    if (!added.empty()) {
      std::string list;
      for (const auto& v : added) list += (list.empty() ? "" : ",") + v;
      sweep::log_line(plan.out, "plan: " + plan.vary.key + " = " + list + " added to the sweep");
    }
    if (vm.count("park")) {
      sweep::park_cases(plan, cases);
      std::cout << "parked: commit " << plan.out.string() << kParkedFiles
                << "the same sweep command continues them (here or on another machine)\n";
      return 0;
    }
    if (vm.count("liggghts")) {
      sweep::export_liggghts_cases(plan, cases);
      std::cout << "LIGGGHTS decks in " << plan.out.string() << "/case_*/in.scene\n"
                << "run:  sbatch " << io::shell_word(plan.out / "slurm_array.sh") << "   or   sh "
                << io::shell_word(plan.out / "run_all.sh") << "\n"
                << "then: powderflow sweep --ingest " << io::shell_word(plan.out) << "\n";
      return 0;
    }
    const auto* stop = stop_on_signals(
        "\npowderflow sweep: stopping each running case at its next frame and parking it; signal again to "
        "kill now\n");
    if (!sweep::run_cases(plan, selected, threads, jobs, stop, continue_set)) {
      std::cout << "stopped by signal " << stop_signal() << ": the running cases are parked; commit "
                << plan.out.string() << kParkedFiles
                << "the same sweep command continues them (here or on another machine); the report so far: "
                << "powderflow sweep --interim " << io::shell_word(plan.out) << "\n";
      return 128 + stop_signal();
    }
    std::string unfinished;  // only --only can leave cases unrun
    for (const auto& c : cases) {
      if (!std::filesystem::exists(c.dir / "analysis" / "summary.json")) unfinished += " " + c.value_text;
    }
    if (!only.empty() && !unfinished.empty()) {
      std::cout << "no report yet: " << plan.vary.key << " =" << unfinished
                << " not finished (the same command without --only runs them; the report so far: powderflow "
                << "sweep --interim " << io::shell_word(plan.out) << ")\n";
      return 0;
    }
  }
  sweep::write_report(plan, cases);
  std::cout << "report: " << (plan.out / "report.html").string() << " and "
            << (plan.out / "report.md").string() << "\n";
  return 0;
}

}  // namespace powderflow::apps
