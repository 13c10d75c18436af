// Reads a PNG back with VTK's reader and samples pixels (origin bottom left).
#pragma once

#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPNGReader.h>
#include <vtkSmartPointer.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <string>

namespace powderflow::viz::testing {

class ImageProbe {
 public:
  explicit ImageProbe(const std::filesystem::path& png) {
    vtkNew<vtkPNGReader> reader;
    reader->SetFileName(png.c_str());
    reader->Update();
    image_ = reader->GetOutput();
  }
  int width() const { return image_->GetDimensions()[0]; }
  int height() const { return image_->GetDimensions()[1]; }
  // RGB in [0, 1].
  std::array<double, 3> rgb(int i, int j) const {
    auto* px = static_cast<unsigned char*>(image_->GetScalarPointer(i, j, 0));
    return {px[0] / 255.0, px[1] / 255.0, px[2] / 255.0};
  }
  // Largest channel difference from `want` at (i, j).
  double distance(int i, int j, const std::array<double, 3>& want) const {
    const auto got = rgb(i, j);
    double d = 0;
    for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(got[c] - want[c]));
    return d;
  }
  // Smallest distance() within +-reach pixels of (i, j): for lines a pixel or
  // two thick whose exact raster position depends on rounding.
  double nearest(int i, int j, const std::array<double, 3>& want, int reach = 2) const {
    double best = 1e9;
    for (int di = -reach; di <= reach; ++di) {
      for (int dj = -reach; dj <= reach; ++dj) best = std::min(best, distance(i + di, j + dj, want));
    }
    return best;
  }
  std::string describe(int i, int j) const {
    const auto c = rgb(i, j);
    return "pixel (" + std::to_string(i) + ", " + std::to_string(j) + ") = (" + std::to_string(c[0]) + ", " +
           std::to_string(c[1]) + ", " + std::to_string(c[2]) + ")";
  }

 private:
  vtkSmartPointer<vtkImageData> image_;
};

}  // namespace powderflow::viz::testing
