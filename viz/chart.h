// Plain-data charts rendered off-screen with VTK's chart API (vtkChartXY):
// line/scatter plots with error bars, a second y-axis on the right (the
// paper's Fig. 4: n_pp left, n_pl and n_ll right), histograms and profiles.
// PNG through the render window, SVG through vtkSVGExporter.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace powderflow::viz {

enum class Axis { kLeft, kRight };
enum class SeriesStyle { kLinePoints, kLine, kPoints, kBars };

struct Series {
  // Every member has a default, so designated initializers may name any subset.
  std::string label{};  // legend entry; empty = not in the legend
  std::vector<double> x{}, y{};
  std::vector<double> yerr{};  // empty or one half-width per point
  std::vector<double> xerr{};  // idem, for profiles plotted as (value, z)
  Axis axis = Axis::kLeft;
  SeriesStyle style = SeriesStyle::kLinePoints;
  std::optional<std::array<double, 3>> color{};  // RGB in [0, 1]; unset = palette
  double bar_width = 0;                          // kBars: in x units; 0 = 0.9 x spacing
};

struct Chart {
  // Every member has a default, so designated initializers may name any subset.
  std::string title{};
  std::string x_label{};  // with units, e.g. "z (d_p)"
  std::string y_label{};
  std::string y2_label{};  // right axis, used when a series has Axis::kRight
  std::vector<Series> series{};
  // Fixed axis ranges; unset = fitted to the data (and error bars).
  std::optional<std::array<double, 2>> x_range{}, y_range{}, y2_range{};
  bool legend = true;
};

// Where the axes ended up, in image pixels (origin bottom left, as VTK
// counts): to place annotations, and for tests to find data points.
struct ChartLayout {
  std::array<double, 2> x_pixels{}, y_pixels{};  // plot area: left/right, bottom/top
  std::array<double, 2> x_range{}, y_range{}, y2_range{};
};

// Throws on empty or inconsistent series (x, y, yerr, xerr sizes).
ChartLayout write_chart_png(const Chart& chart, const std::filesystem::path& png, int width = 1000,
                            int height = 700);
ChartLayout write_chart_svg(const Chart& chart, const std::filesystem::path& svg, int width = 1000,
                            int height = 700);

// PNG or SVG by the file's extension (.png, .svg); throws for any other.
ChartLayout write_chart(const Chart& chart, const std::filesystem::path& path, int width = 1000,
                        int height = 700);

// Counts of values in `bins` equal bins over [lo, hi] as a kBars series
// (values outside and NaN are left out); density = true divides by
// (count * bin width) so the bars integrate to 1.
Series histogram(const std::string& label, const std::vector<double>& values, int bins, double lo, double hi,
                 bool density = false);

}  // namespace powderflow::viz
