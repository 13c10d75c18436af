// The sweep report: DIR/report.html (self-contained: images as base64 data
// URIs, inline CSS, no external requests) and DIR/report.md (images in
// DIR/figures/). Figures after the paper (Fig. 2 flow rate, Fig. 3 snapshots,
// Fig. 4 contacts), coverage statistics, profiles, a comparison with the
// paper's stated results computed from the data, and the run parameters.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "apps/sweep/sweep.h"

namespace powderflow::apps::sweep {

// DIR/report.{html,md}. Throws if a case has not been analysed.
void write_report(const Plan& plan, const std::vector<Case>& cases);

// The same report of `results` into out_dir (the interim report: interim_results;
// left_out names the cases it lacks).
void write_report(const Plan& plan, const std::vector<CaseResult>& results,
                  const std::filesystem::path& out_dir, const std::vector<std::string>& left_out = {});

}  // namespace powderflow::apps::sweep
