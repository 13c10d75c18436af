// Charts of an analysis folder (`powderflow analyze --plots`): read back the
// CSVs that analyze wrote (plain data between stages) and draw them with viz.
#pragma once

#include <filesystem>
#include <vector>

namespace powderflow::apps {

// Writes profiles_phi.png, profiles_velocity.png, profiles_temperature.png,
// coverage_histogram.png, contacts_series.png and kinetic_energy.png (and .svg
// twins) into dir; returns the files written. Throws naming a missing CSV column.
std::vector<std::filesystem::path> write_analysis_plots(const std::filesystem::path& dir);

}  // namespace powderflow::apps
