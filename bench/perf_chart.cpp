// Draws a benchmark chart for docs/performance.md:
//   bench_perf_chart OUT.png|OUT.svg TITLE X_LABEL Y_LABEL DATA
// DATA: one point per line, "series x y [yerr]" (series names without
// spaces, points in order; '#' starts a comment). Needs a display: xvfb-run -a.
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>

#include "viz/chart.h"

namespace viz = powderflow::viz;

int main(int argc, char** argv) {
  if (argc != 6) {
    std::cerr << "usage: bench_perf_chart OUT.png TITLE X_LABEL Y_LABEL DATA\n";
    return 2;
  }
  try {
    std::ifstream in(argv[5]);
    if (!in) throw std::runtime_error(std::string(argv[5]) + ": cannot read");
    viz::Chart chart{.title = argv[2], .x_label = argv[3], .y_label = argv[4]};
    std::map<std::string, std::size_t> index;
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
      ++number;
      if (line.empty() || line[0] == '#') continue;
      std::istringstream fields(line);
      std::string name;
      double x = 0, y = 0, err = 0;
      if (!(fields >> name >> x >> y)) {
        throw std::runtime_error(std::string(argv[5]) + ":" + std::to_string(number) +
                                 ": expected 'series x y [yerr]'");
      }
      const bool has_err = static_cast<bool>(fields >> err);
      auto [it, added] = index.try_emplace(name, chart.series.size());
      if (added) chart.series.push_back({.label = name});
      viz::Series& s = chart.series[it->second];
      s.x.push_back(x);
      s.y.push_back(y);
      if (has_err) s.yerr.push_back(err);
    }
    viz::write_chart(chart, argv[1]);
  } catch (const std::exception& e) {
    std::cerr << "bench_perf_chart: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
