#include "viz/render.h"

#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCoordinate.h>
#include <vtkFloatArray.h>
#include <vtkLookupTable.h>
#include <vtkNew.h>
#include <vtkOpenGLSphereMapper.h>
#include <vtkPNGWriter.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkScalarBarActor.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>
#include <vtkWindowToImageFilter.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "viz/display.h"

namespace powderflow::viz {
ColorBy parse_color_by(const std::string& text) {
  if (text == "species") return ColorBy::kSpecies;
  if (text == "velocity") return ColorBy::kSpeed;
  if (text == "coverage") return ColorBy::kCoverage;
  throw std::runtime_error("--color-by: expected species, velocity or coverage, got '" + text + "'");
}

Crop parse_crop(const std::string& text) {
  Crop c;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%lf:%lf,%lf:%lf%c", &c.x0, &c.x1, &c.z0, &c.z1, &tail) != 4 ||
      !(c.x0 < c.x1) || !(c.z0 < c.z1)) {
    throw std::runtime_error("--crop: expected x0:x1,z0:z1 with x0 < x1 and z0 < z1 (d_p), got '" + text +
                             "'");
  }
  return c;
}

struct XzRenderer::Pipeline {
  vtkNew<vtkRenderWindow> window;
  vtkNew<vtkRenderer> renderer;
  vtkNew<vtkRenderer> legend;  // right-hand strip with the colour bar, off the scene
  vtkNew<vtkPolyData> spheres;
  vtkNew<vtkOpenGLSphereMapper> sphere_mapper;
  vtkNew<vtkActor> sphere_actor;
  vtkNew<vtkPolyData> bar;
  vtkNew<vtkPolyDataMapper> bar_mapper;
  vtkNew<vtkActor> bar_actor;
  vtkNew<vtkTextActor> bar_label;
  vtkNew<vtkTextActor> time_label;
  vtkNew<vtkLookupTable> lut;
  vtkNew<vtkScalarBarActor> color_bar;
};

XzRenderer::XzRenderer(RenderOptions options) : options_(options) {
  if (options_.width < 16 || options_.height < 16 || options_.width > 16384 || options_.height > 16384) {
    throw std::runtime_error("--size: image must be between 16x16 and 16384x16384 pixels, got " +
                             std::to_string(options_.width) + "x" + std::to_string(options_.height));
  }
  ensure_display(options_.width, options_.height);
  pipeline_ = std::make_unique<Pipeline>();
  auto& p = *pipeline_;
  p.window->SetOffScreenRendering(1);
  p.window->SetSize(options_.width, options_.height);
  p.window->AddRenderer(p.renderer);
  p.renderer->SetBackground(kBackgroundWhite.data());

  p.sphere_mapper->SetInputData(p.spheres);
  p.sphere_mapper->SetScaleArray("radius");
  p.sphere_mapper->SetColorModeToDirectScalars();
  p.sphere_mapper->ScalarVisibilityOn();
  p.sphere_actor->SetMapper(p.sphere_mapper);
  // Ambient + diffuse = 1 with a head light: a sphere's centre shows its exact colour.
  p.sphere_actor->GetProperty()->SetAmbient(0.35);
  p.sphere_actor->GetProperty()->SetDiffuse(0.65);
  p.sphere_actor->GetProperty()->SetSpecular(0.0);
  p.renderer->AddActor(p.sphere_actor);

  p.bar_mapper->SetInputData(p.bar);
  p.bar_actor->SetMapper(p.bar_mapper);
  p.bar_actor->GetProperty()->SetColor(0, 0, 0);
  p.bar_actor->GetProperty()->SetLighting(false);
  p.bar_label->SetInput("1 d_p");
  p.bar_label->GetTextProperty()->SetColor(0, 0, 0);
  p.bar_label->GetTextProperty()->SetFontSize(std::max(12, options_.height / 40));
  p.bar_label->GetTextProperty()->SetJustificationToCentered();
  p.bar_label->GetPositionCoordinate()->SetCoordinateSystemToWorld();
  if (options_.scale_bar) {
    p.renderer->AddActor(p.bar_actor);
    p.renderer->AddActor2D(p.bar_label);
  }
  p.time_label->GetTextProperty()->SetColor(0, 0, 0);
  p.time_label->GetTextProperty()->SetFontSize(std::max(12, options_.height / 40));
  p.time_label->GetTextProperty()->SetVerticalJustificationToTop();
  p.time_label->SetPosition(options_.height / 60.0, options_.height * (1 - 1 / 60.0));
  if (options_.time_label) p.renderer->AddActor2D(p.time_label);

  p.lut->SetHueRange(0.667, 0.0);  // blue (low) to red (high)
  p.lut->Build();
  p.color_bar->SetLookupTable(p.lut);
  p.color_bar->SetTitle(options_.color_by == ColorBy::kSpeed ? "|v| (d_p/tau)" : "coverage");
  p.color_bar->SetNumberOfLabels(5);
  p.color_bar->GetTitleTextProperty()->SetColor(0, 0, 0);
  p.color_bar->GetLabelTextProperty()->SetColor(0, 0, 0);
  p.color_bar->GetLabelTextProperty()->ItalicOff();
  p.color_bar->GetLabelTextProperty()->BoldOff();
  p.color_bar->GetTitleTextProperty()->ItalicOff();
  p.color_bar->UnconstrainedFontSizeOn();
  p.color_bar->GetLabelTextProperty()->SetFontSize(std::max(10, options_.height / 50));
  p.color_bar->GetTitleTextProperty()->SetFontSize(std::max(10, options_.height / 45));
  p.color_bar->SetBarRatio(0.3);
  p.color_bar->SetPosition(0.1, 0.1);
  p.color_bar->SetWidth(0.8);
  p.color_bar->SetHeight(0.8);
  if (options_.color_by != ColorBy::kSpecies) {
    p.renderer->SetViewport(0, 0, 1 - kColorBarFraction, 1);
    p.legend->SetViewport(1 - kColorBarFraction, 0, 1, 1);
    p.legend->SetBackground(kBackgroundWhite.data());
    p.legend->AddActor2D(p.color_bar);
    p.window->AddRenderer(p.legend);
  }

  vtkCamera* camera = p.renderer->GetActiveCamera();
  camera->ParallelProjectionOn();
  camera->SetViewUp(0, 0, 1);
}

XzRenderer::~XzRenderer() = default;

void XzRenderer::render_png(const io::Frame& frame, const std::filesystem::path& png,
                            const std::vector<double>& values) {
  std::lock_guard lock(render_mutex());
  auto& p = *pipeline_;
  const auto& part = frame.particles;
  const std::size_t n = part.size();
  if (options_.color_by == ColorBy::kCoverage && values.size() != n) {
    throw std::runtime_error("colouring by coverage needs one value per particle (" + std::to_string(n) +
                             "), got " + std::to_string(values.size()) + ": pass --coverage CSV");
  }

  // The region shown.
  Crop view;
  if (options_.crop) {
    view = *options_.crop;
  } else {
    view.x0 = frame.box.lo[0];
    view.x1 = frame.box.hi[0];
    view.z0 = std::numeric_limits<double>::max();
    view.z1 = std::numeric_limits<double>::lowest();
    for (std::size_t i = 0; i < n; ++i) {
      view.z0 = std::min(view.z0, part.z[i] - part.radius[i]);
      view.z1 = std::max(view.z1, part.z[i] + part.radius[i]);
    }
    if (n == 0) {
      view.z0 = frame.box.lo[2];
      view.z1 = frame.box.hi[2];
    }
    for (double* v : {&view.x0, &view.z0}) *v -= 0.5;  // margin, d_p
    for (double* v : {&view.x1, &view.z1}) *v += 0.5;
  }
  auto visible = [&](std::size_t i) {
    const double r = part.radius[i];
    return part.x[i] + r > view.x0 && part.x[i] - r < view.x1 && part.z[i] + r > view.z0 &&
           part.z[i] - r < view.z1;
  };

  // Colour scale.
  double range[2] = {0.0, 1.0};
  if (options_.value_range) {
    range[0] = (*options_.value_range)[0];
    range[1] = (*options_.value_range)[1];
  } else if (options_.color_by == ColorBy::kSpeed) {
    range[1] = 0;
    for (std::size_t i = 0; i < n; ++i) {
      range[1] = std::max(range[1], std::hypot(part.vx[i], part.vy[i], part.vz[i]));
    }
    if (range[1] <= 0) range[1] = 1;
  }
  p.lut->SetTableRange(range);
  p.lut->Build();

  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  vtkNew<vtkFloatArray> radius;  // the imposter shader misreads a double scale array
  radius->SetName("radius");
  vtkNew<vtkUnsignedCharArray> rgb;
  rgb->SetName("rgb");
  rgb->SetNumberOfComponents(3);
  points->Allocate(static_cast<vtkIdType>(n));
  radius->Allocate(static_cast<vtkIdType>(n));
  rgb->Allocate(static_cast<vtkIdType>(3 * n));
  double y_min = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!visible(i)) continue;
    points->InsertNextPoint(part.x[i], part.y[i], part.z[i]);
    radius->InsertNextValue(static_cast<float>(part.radius[i]));
    y_min = std::min(y_min, part.y[i] - part.radius[i]);
    double value = std::numeric_limits<double>::quiet_NaN();
    if (options_.color_by == ColorBy::kSpeed) value = std::hypot(part.vx[i], part.vy[i], part.vz[i]);
    if (options_.color_by == ColorBy::kCoverage) value = values[i];
    Rgb c = part.species[i] == io::kLubricant ? kLubricantYellow
            : part.species[i] == io::kBed     ? kBedGrey
                                              : kBulkBlue;
    if (!std::isnan(value)) p.lut->GetColor(value, c.data());
    const unsigned char bytes[3] = {static_cast<unsigned char>(std::lround(255 * c[0])),
                                    static_cast<unsigned char>(std::lround(255 * c[1])),
                                    static_cast<unsigned char>(std::lround(255 * c[2]))};
    rgb->InsertNextTypedTuple(bytes);
  }
  const vtkIdType shown = points->GetNumberOfPoints();
  vtkNew<vtkCellArray> verts;  // imposters draw only points with vertex cells
  verts->AllocateExact(shown, shown);
  for (vtkIdType i = 0; i < shown; ++i) verts->InsertNextCell(1, &i);
  p.spheres->Initialize();
  p.spheres->SetPoints(points);
  p.spheres->SetVerts(verts);
  p.spheres->GetPointData()->AddArray(radius);
  p.spheres->GetPointData()->SetScalars(rgb);
  p.spheres->Modified();

  // Camera on -y looking +y: x to the right, z up (looking along -y mirrors x).
  const double cx = 0.5 * (view.x0 + view.x1);
  const double cz = 0.5 * (view.z0 + view.z1);
  const double scene_width =
      options_.width * (options_.color_by == ColorBy::kSpecies ? 1.0 : 1 - kColorBarFraction);
  const double aspect = scene_width / options_.height;
  const double half_height = std::max(0.5 * (view.z1 - view.z0), 0.5 * (view.x1 - view.x0) / aspect);
  const double front = y_min - 1.0;  // scale bar plane, in front of every sphere
  vtkCamera* camera = p.renderer->GetActiveCamera();
  camera->SetFocalPoint(cx, 0, cz);
  camera->SetPosition(cx, front - 10.0, cz);
  camera->SetViewUp(0, 0, 1);
  camera->SetParallelScale(half_height);

  // Scale bar: 1 d_p long in world units, bottom left of the visible area.
  const double unit_pixels = options_.height / (2 * half_height);  // pixels per d_p
  const double thickness = std::max(3.0, options_.height / 150.0) / unit_pixels;
  const double margin = 0.04 * 2 * half_height;
  const double bx = cx - half_height * aspect + margin;
  const double bz = cz - half_height + margin;
  vtkNew<vtkPoints> bar_points;
  bar_points->InsertNextPoint(bx, front, bz);
  bar_points->InsertNextPoint(bx + 1.0, front, bz);
  bar_points->InsertNextPoint(bx + 1.0, front, bz + thickness);
  bar_points->InsertNextPoint(bx, front, bz + thickness);
  vtkNew<vtkCellArray> quad;
  const vtkIdType corners[4] = {0, 1, 2, 3};
  quad->InsertNextCell(4, corners);
  p.bar->Initialize();
  p.bar->SetPoints(bar_points);
  p.bar->SetPolys(quad);
  p.bar->Modified();
  p.bar_label->GetPositionCoordinate()->SetValue(bx + 0.5, front, bz + thickness + 0.25 * margin);

  char time_text[64];
  std::snprintf(time_text, sizeof time_text, "t = %.6g tau", frame.time);
  p.time_label->SetInput(time_text);

  p.renderer->ResetCameraClippingRange();
  p.window->Render();
  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(p.window);
  grab->ShouldRerenderOff();
  grab->ReadFrontBufferOff();
  grab->Update();
  if (png.has_parent_path()) std::filesystem::create_directories(png.parent_path());
  vtkNew<vtkPNGWriter> writer;
  writer->SetFileName(png.c_str());
  writer->SetInputConnection(grab->GetOutputPort());
  writer->Write();
  if (writer->GetErrorCode() != 0) throw std::runtime_error("cannot write " + png.string());
}

}  // namespace powderflow::viz
