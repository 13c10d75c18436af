#include "viz/chart.h"

#include <vtkAxis.h>
#include <vtkChartLegend.h>
#include <vtkChartXY.h>
#include <vtkContextScene.h>
#include <vtkContextView.h>
#include <vtkDoubleArray.h>
#include <vtkNew.h>
#include <vtkPNGWriter.h>
#include <vtkPlot.h>
#include <vtkPlotBar.h>
#include <vtkPlotLine.h>
#include <vtkPlotPoints.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSVGExporter.h>
#include <vtkTable.h>
#include <vtkTextProperty.h>
#include <vtkWindowToImageFilter.h>

#include <algorithm>
#include <functional>
#include <limits>
#include <stdexcept>

#include "viz/display.h"

namespace powderflow::viz {
namespace {

// Tableau 10: distinguishable, and readable in grey scale print.
constexpr std::array<std::array<double, 3>, 8> kPalette = {{{0.122, 0.467, 0.706},
                                                            {1.000, 0.498, 0.055},
                                                            {0.173, 0.627, 0.173},
                                                            {0.839, 0.153, 0.157},
                                                            {0.580, 0.404, 0.741},
                                                            {0.549, 0.337, 0.294},
                                                            {0.890, 0.467, 0.761},
                                                            {0.498, 0.498, 0.498}}};

void check(const Chart& chart, int width, int height) {
  if (width < 100 || height < 100 || width > 8192 || height > 8192) {
    throw std::runtime_error("chart '" + chart.title + "': size must be 100..8192 pixels a side, got " +
                             std::to_string(width) + "x" + std::to_string(height));
  }
  if (chart.series.empty()) throw std::runtime_error("chart '" + chart.title + "' has no series");
  for (const auto& s : chart.series) {
    const auto n = s.x.size();
    if (n == 0 || s.y.size() != n || (!s.yerr.empty() && s.yerr.size() != n) ||
        (!s.xerr.empty() && s.xerr.size() != n)) {
      throw std::runtime_error("chart '" + chart.title + "', series '" + s.label +
                               "': x, y (and yerr, xerr if given) need the same non-zero length");
    }
  }
}

vtkNew<vtkTable> make_table(const std::vector<double>& x, const std::vector<double>& y) {
  vtkNew<vtkTable> table;
  for (const char* name : {"x", "y"}) {
    vtkNew<vtkDoubleArray> column;
    column->SetName(name);
    table->AddColumn(column);
  }
  table->SetNumberOfRows(static_cast<vtkIdType>(x.size()));
  for (std::size_t i = 0; i < x.size(); ++i) {
    table->SetValue(static_cast<vtkIdType>(i), 0, x[i]);
    table->SetValue(static_cast<vtkIdType>(i), 1, y[i]);
  }
  return table;
}

double span(const std::vector<double>& v) {
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  return *hi - *lo;
}

// Error bars as separate segments (vtkPlotLine with PolyLine off draws
// P0P1, P2P3, ...), with caps; VTK 9.1's plots have no error bars.
void add_error_bars(vtkChartXY* chart, const Series& s, const std::array<double, 3>& color, double line_width,
                    int corner) {
  std::vector<double> ex, ey;
  auto segment = [&](double x0, double y0, double x1, double y1) {
    ex.insert(ex.end(), {x0, x1});
    ey.insert(ey.end(), {y0, y1});
  };
  const double cap_x = 0.01 * (span(s.x) > 0 ? span(s.x) : 1.0);
  const double cap_y = 0.01 * (span(s.y) > 0 ? span(s.y) : 1.0);
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    if (!s.yerr.empty() && s.yerr[i] > 0) {
      const double lo = s.y[i] - s.yerr[i], hi = s.y[i] + s.yerr[i];
      segment(s.x[i], lo, s.x[i], hi);
      segment(s.x[i] - cap_x, lo, s.x[i] + cap_x, lo);
      segment(s.x[i] - cap_x, hi, s.x[i] + cap_x, hi);
    }
    if (!s.xerr.empty() && s.xerr[i] > 0) {
      const double lo = s.x[i] - s.xerr[i], hi = s.x[i] + s.xerr[i];
      segment(lo, s.y[i], hi, s.y[i]);
      segment(lo, s.y[i] - cap_y, lo, s.y[i] + cap_y);
      segment(hi, s.y[i] - cap_y, hi, s.y[i] + cap_y);
    }
  }
  if (ex.empty()) return;
  auto table = make_table(ex, ey);
  auto* bars = vtkPlotLine::SafeDownCast(chart->AddPlot(vtkChart::LINE));
  bars->SetInputData(table, 0, 1);
  bars->SetPolyLine(false);
  bars->SetMarkerStyle(vtkPlotPoints::NONE);
  bars->SetColor(color[0], color[1], color[2]);
  bars->SetWidth(static_cast<float>(line_width));
  bars->SetLegendVisibility(false);
  chart->SetPlotCorner(bars, corner);
}

ChartLayout render(const Chart& chart, int width, int height,
                   const std::function<void(vtkRenderWindow*)>& output) {
  check(chart, width, height);
  ensure_display(width, height);
  std::lock_guard lock(render_mutex());  // held until the view below is gone
  vtkNew<vtkContextView> view;
  view->GetRenderer()->SetBackground(1, 1, 1);
  vtkRenderWindow* window = view->GetRenderWindow();
  window->SetOffScreenRendering(1);
  window->SetSize(width, height);
  vtkNew<vtkChartXY> xy;
  view->GetScene()->AddItem(xy);

  const int font = std::max(10, height / 45);
  const double line_width = std::max(2.0, height / 300.0);
  xy->SetTitle(chart.title);
  xy->GetTitleProperties()->SetFontSize(font + 4);
  xy->GetTitleProperties()->SetColor(0, 0, 0);
  bool right = false;
  std::vector<vtkSmartPointer<vtkTable>> tables;  // kept alive until rendered
  for (std::size_t k = 0; k < chart.series.size(); ++k) {
    const Series& s = chart.series[k];
    const auto color = s.color.value_or(kPalette[k % kPalette.size()]);
    const int corner = s.axis == Axis::kRight ? 1 : 0;  // 1 = bottom x, right y
    right = right || s.axis == Axis::kRight;
    auto table = make_table(s.x, s.y);
    tables.emplace_back(table.Get());
    // A line through one point (a sweep of one case) is its marker: VTK would draw nothing and complain.
    const SeriesStyle style =
        s.x.size() < 2 && (s.style == SeriesStyle::kLine || s.style == SeriesStyle::kLinePoints)
            ? SeriesStyle::kPoints
            : s.style;
    vtkPlot* plot = nullptr;
    switch (style) {
      case SeriesStyle::kBars: {
        plot = xy->AddPlot(vtkChart::BAR);
        std::vector<double> sorted = s.x;
        std::sort(sorted.begin(), sorted.end());
        double spacing = std::numeric_limits<double>::max();
        for (std::size_t i = 1; i < sorted.size(); ++i)
          spacing = std::min(spacing, sorted[i] - sorted[i - 1]);
        if (sorted.size() < 2 || spacing <= 0) spacing = 1;
        vtkPlotBar::SafeDownCast(plot)->SetWidth(
            static_cast<float>(s.bar_width > 0 ? s.bar_width : 0.9 * spacing));
        break;
      }
      case SeriesStyle::kPoints:
        plot = xy->AddPlot(vtkChart::POINTS);
        break;
      case SeriesStyle::kLine:
      case SeriesStyle::kLinePoints:
        plot = xy->AddPlot(vtkChart::LINE);
        plot->SetWidth(static_cast<float>(line_width));
        break;
    }
    plot->SetInputData(table, 0, 1);
    plot->SetColor(color[0], color[1], color[2]);
    if (auto* points = vtkPlotPoints::SafeDownCast(plot)) {
      const bool markers = style != SeriesStyle::kLine;
      points->SetMarkerStyle(markers ? vtkPlotPoints::CIRCLE : vtkPlotPoints::NONE);
      points->SetMarkerSize(static_cast<float>(3 * line_width + 4));
    }
    plot->SetLabel(s.axis == Axis::kRight && !chart.y2_label.empty() ? s.label + " (right axis)" : s.label);
    plot->SetLegendVisibility(!s.label.empty());
    xy->SetPlotCorner(plot, corner);
    add_error_bars(xy, s, color, line_width, corner);
  }

  auto style_axis = [&](int location, const std::string& title,
                        const std::optional<std::array<double, 2>>& range) {
    vtkAxis* axis = xy->GetAxis(location);
    axis->SetTitle(title);
    axis->GetTitleProperties()->SetFontSize(font + 2);
    axis->GetTitleProperties()->SetColor(0, 0, 0);
    axis->GetTitleProperties()->BoldOff();
    axis->GetLabelProperties()->SetFontSize(font);
    axis->GetLabelProperties()->SetColor(0, 0, 0);
    if (range) {
      axis->SetBehavior(vtkAxis::FIXED);
      axis->SetRange((*range)[0], (*range)[1]);
    }
    return axis;
  };
  vtkAxis* bottom = style_axis(vtkAxis::BOTTOM, chart.x_label, chart.x_range);
  vtkAxis* left = style_axis(vtkAxis::LEFT, chart.y_label, chart.y_range);
  vtkAxis* right_axis = style_axis(vtkAxis::RIGHT, chart.y2_label, chart.y2_range);
  right_axis->SetVisible(right);
  xy->SetShowLegend(chart.legend);
  xy->GetLegend()->GetLabelProperties()->SetFontSize(font);
  // Above the plot area, not over the data.
  xy->GetLegend()->SetInline(false);
  xy->GetLegend()->SetHorizontalAlignment(vtkChartLegend::CENTER);
  xy->GetLegend()->SetVerticalAlignment(vtkChartLegend::TOP);

  window->Render();
  output(window);

  ChartLayout layout;
  layout.x_pixels = {bottom->GetPoint1()[0], bottom->GetPoint2()[0]};
  layout.y_pixels = {left->GetPoint1()[1], left->GetPoint2()[1]};
  layout.x_range = {bottom->GetMinimum(), bottom->GetMaximum()};
  layout.y_range = {left->GetMinimum(), left->GetMaximum()};
  layout.y2_range = {right_axis->GetMinimum(), right_axis->GetMaximum()};
  return layout;
}

void make_parent(const std::filesystem::path& path) {
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
}

}  // namespace

ChartLayout write_chart_png(const Chart& chart, const std::filesystem::path& png, int width, int height) {
  return render(chart, width, height, [&](vtkRenderWindow* window) {
    vtkNew<vtkWindowToImageFilter> grab;
    grab->SetInput(window);
    grab->ShouldRerenderOff();
    grab->ReadFrontBufferOff();
    grab->Update();
    make_parent(png);
    vtkNew<vtkPNGWriter> writer;
    writer->SetFileName(png.c_str());
    writer->SetInputConnection(grab->GetOutputPort());
    writer->Write();
    if (writer->GetErrorCode() != 0) throw std::runtime_error("cannot write " + png.string());
  });
}

ChartLayout write_chart_svg(const Chart& chart, const std::filesystem::path& svg, int width, int height) {
  return render(chart, width, height, [&](vtkRenderWindow* window) {
    make_parent(svg);
    vtkNew<vtkSVGExporter> exporter;
    exporter->SetRenderWindow(window);
    exporter->SetFileName(svg.c_str());
    exporter->Write();
    if (!std::filesystem::exists(svg)) throw std::runtime_error("cannot write " + svg.string());
  });
}

ChartLayout write_chart(const Chart& chart, const std::filesystem::path& path, int width, int height) {
  const std::string ext = path.extension().string();
  if (ext == ".png") return write_chart_png(chart, path, width, height);
  if (ext == ".svg") return write_chart_svg(chart, path, width, height);
  throw std::runtime_error("chart '" + chart.title + "': cannot write " + path.string() +
                           ": expected a .png or .svg file name");
}

Series histogram(const std::string& label, const std::vector<double>& values, int bins, double lo, double hi,
                 bool density) {
  if (bins < 1 || !(lo < hi)) {
    throw std::runtime_error("histogram '" + label + "': need bins >= 1 and lo < hi");
  }
  Series s;
  s.label = label;
  s.style = SeriesStyle::kBars;
  const double width = (hi - lo) / bins;
  s.bar_width = 0.9 * width;
  s.y.assign(bins, 0.0);
  for (int b = 0; b < bins; ++b) s.x.push_back(lo + (b + 0.5) * width);
  double counted = 0;
  for (double v : values) {
    if (!(v >= lo && v <= hi)) continue;
    const int b = std::min(bins - 1, static_cast<int>((v - lo) / width));
    s.y[b] += 1;
    counted += 1;
  }
  if (density && counted > 0) {
    for (double& y : s.y) y /= counted * width;
  }
  return s;
}

}  // namespace powderflow::viz
