#include "viz/chart.h"

#include <gtest/gtest.h>
#include <vtkObjectFactory.h>
#include <vtkOutputWindow.h>
#include <vtkSmartPointer.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "tests/viz/image_probe.h"

namespace powderflow::viz {
namespace {

namespace fs = std::filesystem;
using testing::ImageProbe;

constexpr std::array<double, 3> kRed{1, 0, 0};
constexpr std::array<double, 3> kGreen{0, 0.8, 0};
constexpr std::array<double, 3> kWhite{1, 1, 1};

fs::path temp_file(const std::string& name) {
  return fs::temp_directory_path() / ("powderflow_chart_" + std::to_string(::getpid()) + "_" + name);
}

// Pixel of data point (x, y) on the left (or right) y-axis.
std::array<int, 2> pixel(const ChartLayout& l, double x, double y, bool right = false) {
  const auto& yr = right ? l.y2_range : l.y_range;
  const double px =
      l.x_pixels[0] + (x - l.x_range[0]) / (l.x_range[1] - l.x_range[0]) * (l.x_pixels[1] - l.x_pixels[0]);
  const double py = l.y_pixels[0] + (y - yr[0]) / (yr[1] - yr[0]) * (l.y_pixels[1] - l.y_pixels[0]);
  return {static_cast<int>(std::lround(px)), static_cast<int>(std::lround(py))};
}

// Fig. 4 layout: one series on each y-axis, with fixed ranges.
Chart two_axis_chart() {
  Chart c;
  c.title = "contacts";
  c.x_label = "N_r";
  c.y_label = "<n_pp>";
  c.y2_label = "<n_pl>";
  c.x_range = std::array<double, 2>{0, 10};
  c.y_range = std::array<double, 2>{0, 1};
  c.y2_range = std::array<double, 2>{0, 100};
  c.legend = false;
  Series left;
  left.label = "n_pp";
  left.x = {0, 10};
  left.y = {0.25, 0.25};
  left.style = SeriesStyle::kLine;
  left.color = kRed;
  Series right;
  right.label = "n_pl";
  right.x = {2, 8};
  right.y = {80, 80};
  right.yerr = {5, 5};
  right.axis = Axis::kRight;
  right.style = SeriesStyle::kPoints;
  right.color = kGreen;
  c.series = {left, right};
  return c;
}

TEST(WriteChartPng, HasTheAskedSizeAndDrawsDataWhereItBelongs) {
  const fs::path png = temp_file("two_axes.png");
  const ChartLayout layout = write_chart_png(two_axis_chart(), png, 640, 480);
  const ImageProbe image(png);
  ASSERT_EQ(image.width(), 640);
  ASSERT_EQ(image.height(), 480);
  EXPECT_EQ(layout.y2_range[1], 100);
  EXPECT_GT(layout.x_pixels[1] - layout.x_pixels[0], 300);  // the plot area is most of the image

  // The red line at y = 0.25 (left axis) across the plot.
  for (double x : {2.5, 5.0, 7.5}) {
    const auto [i, j] = pixel(layout, x, 0.25);
    EXPECT_LT(image.nearest(i, j, kRed), 0.1) << image.describe(i, j);
    // Well above the line (y = 0.6 left) is background.
    const auto [bi, bj] = pixel(layout, x, 0.6);
    EXPECT_LT(image.distance(bi, bj, kWhite), 1e-3) << image.describe(bi, bj);
  }
  // Green markers at (2, 80) and (8, 80) on the right axis; y = 80 on the
  // left scale would be outside the plot.
  for (double x : {2.0, 8.0}) {
    const auto [i, j] = pixel(layout, x, 80, true);
    EXPECT_LT(image.distance(i, j, kGreen), 0.1) << image.describe(i, j);
  }
  // Error bar: 5 above the marker at x = 2 (past the marker radius) is green.
  const auto [ei, ej] = pixel(layout, 2.0, 84.0, true);
  EXPECT_LT(image.nearest(ei, ej, kGreen), 0.15) << image.describe(ei, ej);
  // ... and none beyond the bar's end.
  const auto [ni, nj] = pixel(layout, 2.0, 90.0, true);
  EXPECT_LT(image.distance(ni, nj, kWhite), 1e-3) << image.describe(ni, nj);
  fs::remove(png);
}

// Titles with descenders ("g", "p") on every outer axis: their ink must end
// inside the image, so the outermost rows and columns stay background.
TEST(WriteChartPng, OuterTitlesAreNotClippedAtTheImageEdge) {
  Chart c = two_axis_chart();
  c.title = "gpqy title";
  c.x_label = "log10 time step (tau), gpqy";
  c.y_label = "log10 gpqy";
  c.y2_label = "gpqy right";
  c.legend = true;
  for (const auto& [w, h] : {std::pair{640, 480}, std::pair{1000, 700}}) {
    const fs::path png = temp_file("edges.png");
    write_chart_png(c, png, w, h);
    const ImageProbe image(png);
    for (int edge = 0; edge < 2; ++edge) {
      for (int i = 0; i < w; ++i) {
        ASSERT_LT(image.distance(i, edge, kWhite), 1e-3) << w << "x" << h << " bottom " << image.describe(i, edge);
        ASSERT_LT(image.distance(i, h - 1 - edge, kWhite), 1e-3) << w << "x" << h << " top "
                                                                  << image.describe(i, h - 1 - edge);
      }
      for (int j = 0; j < h; ++j) {
        ASSERT_LT(image.distance(edge, j, kWhite), 1e-3) << w << "x" << h << " left " << image.describe(edge, j);
        ASSERT_LT(image.distance(w - 1 - edge, j, kWhite), 1e-3) << w << "x" << h << " right "
                                                                  << image.describe(w - 1 - edge, j);
      }
    }
    fs::remove(png);
  }
}

TEST(WriteChartSvg, WritesAnSvgDocument) {
  const fs::path svg = temp_file("two_axes.svg");
  write_chart_svg(two_axis_chart(), svg, 640, 480);
  std::ifstream in(svg);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("<svg"), std::string::npos);
  EXPECT_NE(text.str().find("width=\"640\" height=\"480\""), std::string::npos);
  // The series colours as vector strokes: red line, green markers.
  EXPECT_NE(text.str().find("stroke=\"#ff0000\""), std::string::npos);
  EXPECT_NE(text.str().find("stroke=\"#00cc00\""), std::string::npos);
  fs::remove(svg);
}

TEST(WriteChart, ChoosesTheFormatByExtension) {
  const fs::path png = temp_file("by_extension.png");
  const fs::path svg = temp_file("by_extension.svg");
  write_chart(two_axis_chart(), png, 300, 200);
  write_chart(two_axis_chart(), svg, 300, 200);
  EXPECT_EQ(ImageProbe(png).width(), 300);
  std::ifstream in(svg);
  std::string first_tag;
  in >> first_tag;
  EXPECT_EQ(first_tag, "<svg");
  EXPECT_THROW(write_chart(two_axis_chart(), temp_file("chart.pdf")), std::runtime_error);
  fs::remove(png);
  fs::remove(svg);
}

TEST(Histogram, CountsValuesPerBin) {
  const Series h = histogram("coverage", {0.05, 0.15, 0.15, 0.95, 1.0, -0.1, NAN}, 10, 0.0, 1.0);
  ASSERT_EQ(h.x.size(), 10u);
  EXPECT_DOUBLE_EQ(h.x[0], 0.05);
  EXPECT_EQ(h.y[0], 1);
  EXPECT_EQ(h.y[1], 2);
  EXPECT_EQ(h.y[9], 2);  // 0.95 and the upper edge 1.0
  const Series d = histogram("coverage", {0.05, 0.15, 0.15, 0.95}, 10, 0.0, 1.0, true);
  double integral = 0;
  for (double y : d.y) integral += y * 0.1;
  EXPECT_NEAR(integral, 1.0, 1e-12);
  EXPECT_THROW(histogram("bad", {}, 0, 0, 1), std::runtime_error);
}

TEST(WriteChartPng, HistogramBarsReachTheirCounts) {
  Chart c;
  c.title = "coverage distribution";
  c.x_label = "coverage";
  c.y_label = "count";
  c.legend = false;
  c.x_range = std::array<double, 2>{0, 1};
  c.y_range = std::array<double, 2>{0, 4};
  Series h = histogram("coverage", {0.1, 0.1, 0.1, 0.6}, 2, 0.0, 1.0);
  h.color = kRed;
  c.series = {h};
  const fs::path png = temp_file("histogram.png");
  const ChartLayout layout = write_chart_png(c, png, 600, 400);
  const ImageProbe image(png);
  // Bin [0, 0.5): 3 counts; bin [0.5, 1]: 1.
  auto at = [&](double x, double y) { return pixel(layout, x, y); };
  for (auto [x, y, want] : {std::tuple{0.25, 2.8, kRed}, std::tuple{0.25, 3.3, kWhite},
                            std::tuple{0.75, 0.8, kRed}, std::tuple{0.75, 1.3, kWhite}}) {
    const auto [i, j] = at(x, y);
    EXPECT_LT(image.distance(i, j, want), 0.1)
        << image.describe(i, j) << " at data (" << x << ", " << y << ")";
  }
  fs::remove(png);
}

// Every message VTK prints while it lives (errors and warnings included).
class CapturedVtkOutput : public vtkOutputWindow {
 public:
  static CapturedVtkOutput* New();
  vtkTypeMacro(CapturedVtkOutput, vtkOutputWindow);
  void DisplayText(const char* text) override { text_ += text; }
  const std::string& text() const { return text_; }

 private:
  std::string text_;
};
vtkStandardNewMacro(CapturedVtkOutput);

// A sweep of one case charts one-point series (Fig. 2, profiles per N_r): a
// line through one point is drawn as its marker, silently.
TEST(WriteChartPng, AOnePointLineIsDrawnAsItsPointWithoutVtkMessages) {
  Chart c;
  c.x_range = std::array<double, 2>{0, 10};
  c.y_range = std::array<double, 2>{0, 1};
  c.legend = true;
  Series line{.label = "one case", .x = {5}, .y = {0.5}, .style = SeriesStyle::kLine, .color = kRed};
  Series with_points = line;
  with_points.style = SeriesStyle::kLinePoints;
  with_points.x = {2};
  with_points.yerr = {0.1};
  with_points.color = kGreen;
  c.series = {line, with_points};
  const fs::path png = temp_file("one_point.png");
  const vtkSmartPointer<vtkOutputWindow> before = vtkOutputWindow::GetInstance();
  vtkNew<CapturedVtkOutput> captured;
  vtkOutputWindow::SetInstance(captured);
  const ChartLayout layout = write_chart_png(c, png, 600, 400);
  vtkOutputWindow::SetInstance(before);
  EXPECT_EQ(captured->text(), "");
  const ImageProbe image(png);
  for (auto [x, colour] : {std::pair{5.0, kRed}, std::pair{2.0, kGreen}}) {
    const auto [i, j] = pixel(layout, x, 0.5);
    EXPECT_LT(image.nearest(i, j, colour), 0.1) << image.describe(i, j) << " at x = " << x;
  }
  fs::remove(png);
}

TEST(WriteChartPng, RejectsInconsistentSeries) {
  Chart c;
  Series bad;
  bad.label = "bad";
  bad.x = {0, 1};
  bad.y = {0};
  c.series = {bad};
  EXPECT_THROW(write_chart_png(c, temp_file("bad.png")), std::runtime_error);
  c.series = {};
  EXPECT_THROW(write_chart_png(c, temp_file("empty.png")), std::runtime_error);
}

}  // namespace
}  // namespace powderflow::viz
