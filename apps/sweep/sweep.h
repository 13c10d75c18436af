// powderflow sweep: one scene, one key varied over a list of values (others
// may follow it, --with), each case
// run (or exported to LIGGGHTS), analysed and gathered into one report.
//
// Layout of a sweep folder:
//   DIR/sweep.json                 the plan (scene, key, values, companions, overrides)
//   DIR/sweep.log                  one line per case and action (ran, continued, skipped)
//   DIR/case_<key>=<value>/        scene.ini (resolved), run.h5 or in.scene + data.scene,
//                                  analysis/ (powderflow analyze output), case.json,
//                                  carry/ (a case carried between machines: checkpoint.h5
//                                  and segment-STEP/ analyses, see park_cases)
//   DIR/report.html, DIR/report.md (+ DIR/figures/)
//   DIR/interim/                   report.html, report.md, figures/ of an unfinished sweep
//                                  (--interim) and the merged analyses of its carried cases
#pragma once

#include <atomic>
#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "io/json.h"
#include "io/scene.h"

namespace powderflow::apps::sweep {

struct Vary {
  std::string key;                       // a scene key, e.g. lubricant.number_ratio
  std::vector<std::string> value_texts;  // as given (they name the case folders)
  std::vector<double> values;
};

// Parses "section.key=v1,v2,...". Throws std::runtime_error naming the option,
// the key or the item for an unknown key, an empty or non-numeric item, or (when
// distinct) a repeated value.
Vary parse_vary(const std::string& text, const std::string& option = "--vary", bool distinct = true);

struct Plan {
  std::string scene_path;
  Vary vary;
  // --with: keys set alongside the varied one, value k in case k (a bulk-lubricant
  // cohesion with the lubricant-bed one, say); the cases keep vary's names.
  std::vector<Vary> with;
  std::vector<std::string> overrides;  // --set, applied to every case
  std::filesystem::path out;
};

struct Case {
  std::string value_text;
  double value = 0;
  std::filesystem::path dir;
  io::Scene scene;
};

// The cases named by `only` ("v1,v2", values of plan.vary, in any spelling of
// the number), in plan order. Throws naming an item that is not a number or
// not one of the plan's values.
std::vector<Case> select_cases(const Plan& plan, const std::vector<Case>& cases, const std::string& only);

// Throws unless every --with has as many values as --vary and no key is given twice.
void check_with(const Plan& plan);

// Reads (and so validates) every case's scene.
std::vector<Case> make_cases(const Plan& plan);
// The cases as their folders record them (each case's resolved scene.ini, where
// written): for reading a sweep folder whose plan's scene file is not here.
std::vector<Case> recorded_cases(const Plan& plan);

// DIR/sweep.json: written by a new sweep, read back by --ingest. A plan may add
// values to the folder's (its cases are kept); it refuses a folder holding a
// different plan (another scene, key or overrides, or a planned case dropped or
// given other companions). Returns the values added to the folder's plan.
std::vector<std::string> write_plan(const Plan& plan);
Plan read_plan(const std::filesystem::path& out);

// Appends "UTC-time case: message" to DIR/sweep.log and echoes it to stderr.
void log_line(const std::filesystem::path& out, const std::string& message);

// Runs (or continues from its checkpoint, or skips when finished) every case
// and analyses it. threads: OpenMP threads per case; jobs: cases run side by
// side (each its own engine; the results do not depend on it). A failed case
// is logged and the others go on; then its error is thrown (several: one
// message naming each case). Once `stop` is set (a signal) no case starts, and
// the running ones stop at their next frame and are parked (park_cases).
// Returns false if it stopped so.
// continue_set (--continue-set): "key=value" stability-check settings for the
// cases continued from a checkpoint in this call only (check_continue_set).
bool run_cases(const Plan& plan, const std::vector<Case>& cases, int threads, int jobs = 1,
               const std::atomic<bool>* stop = nullptr, const std::vector<std::string>& continue_set = {});

// --continue-set: run.max_overlap or run.check_every for the continuations of
// one sweep command, to take a case past a stability stop it would otherwise
// meet again at the same step (the engine is deterministic). They change no
// physics, so the case stays the plan's; a later continuation uses the plan's
// values again. Throws naming the item for another key, or a value a case's
// scene refuses.
void check_continue_set(const std::vector<std::string>& items, const std::vector<Case>& cases);

// --park: makes every case portable for the next session or machine: for a case
// with a trajectory here, its last checkpoint goes to case/carry/checkpoint.h5
// and, once in the averaging window, the trajectory's analysis to
// case/carry/segment-STEP/; an unfinished run.h5 is renamed so the next sweep
// continues from the carried checkpoint into a new segment. The sweep then
// analyses a carried case by merging its segments (powderflow merge).
void park_cases(const Plan& plan, const std::vector<Case>& cases);

// --status: where each case stands (finished, carried at t, in progress, not
// started; its recorded steady state; its analysis's <Q_p> and bulk
// acceleration, or its last carried segment's), from the folder's files
// alone: runs nothing and writes nothing.
void print_status(const Plan& plan, const std::vector<Case>& cases, std::ostream& out);

// --liggghts: each case settled in our engine and exported as a LIGGGHTS deck
// (case/in.scene + data.scene), plus DIR/slurm_array.sh and DIR/run_all.sh.
void export_liggghts_cases(const Plan& plan, const std::vector<Case>& cases);

// --ingest: analyses each case's LIGGGHTS dumps (case/dump.scene) with the
// scene it was exported with (case/scene.ini; cases from recorded_cases).
void ingest_liggghts_cases(const Plan& plan, const std::vector<Case>& cases);

// Every recorded run of a case (case/wall.json, else case.json's one run).
struct WallRecord {
  double seconds = 0.0;         // net of the pauses
  double paused_seconds = 0.0;  // stopped (SIGSTOP) during the runs, where measured
  std::size_t runs = 0;
  std::vector<std::string> machines;  // as recorded, each once
  std::size_t runs_without_machine = 0;
  WallRecord& operator+=(const WallRecord& other);
};

// The case's analysis summary and how its averaging window was chosen
// (case.json), for the report. Throws if the case has not been analysed.
struct CaseResult {
  const Case* c = nullptr;
  std::filesystem::path analysis_dir;  // summary.json and the CSVs: case/analysis
  io::Json summary;                    // analysis_dir/summary.json
  io::Json case_info;                  // case.json
  bool steady = false;                 // false: averaged over the last half of the run
  std::string interim;                 // unfinished (an interim report): where it stands; else empty
  WallRecord wall;
};
CaseResult load_result(const Case& c);

// --interim: the report's inputs from what the folder holds now, for a sweep
// whose cases are not all finished. A finished case is load_result's; a carried
// case is the merge of its carried segments so far, written to
// work/<case folder>/ (its snapshot: the carried checkpoint); a case with
// neither is left out and named in *left_out. Reads the case folders only, so
// it is safe beside a running sweep.
std::vector<CaseResult> interim_results(const std::vector<Case>& cases, const std::filesystem::path& work,
                                        std::vector<std::string>& left_out);

}  // namespace powderflow::apps::sweep
