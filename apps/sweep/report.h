// The sweep report: DIR/report.html (self-contained: images as base64 data
// URIs, inline CSS, no external requests) and DIR/report.md (images in
// DIR/figures/). Figures after the paper (Fig. 2 flow rate, Fig. 3 snapshots,
// Fig. 4 contacts), coverage statistics, profiles, a comparison with the
// paper's stated results computed from the data, and the run parameters.
#pragma once

#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "apps/sweep/sweep.h"

namespace powderflow::apps::sweep {

// DIR/report.{html,md}. Throws if a case has not been analysed.
void write_report(const Plan& plan, const std::vector<Case>& cases);

// --interim: the report of the folder as it stands (interim_results) into
// DIR/interim/, made whole in DIR/interim.partial/ and swapped in, so a failure
// leaves the previous one. Names each case left out on `log`; throws when no
// case has anything to show. Returns DIR/interim.
std::filesystem::path write_interim_report(const Plan& plan, const std::vector<Case>& cases,
                                           std::ostream& log);

// The same report of `results` into out_dir (the interim report: interim_results;
// left_out names the cases it lacks).
void write_report(const Plan& plan, const std::vector<CaseResult>& results,
                  const std::filesystem::path& out_dir, const std::vector<std::string>& left_out = {});

}  // namespace powderflow::apps::sweep
