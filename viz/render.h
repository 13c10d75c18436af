// Off-screen snapshots of a frame in the x–z plane, like Fig. 3 of the paper:
// orthographic camera on -y looking +y (x to the right, z up), spheres drawn
// at their true radii with OpenGL imposters (vtkOpenGLSphereMapper), bulk
// blue, lubricant yellow, bed grey, a 1 d_p scale bar. Starts a private Xvfb
// when no X display is reachable (viz/display.h).
#pragma once

#include <array>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "io/frame.h"

namespace powderflow::viz {

enum class ColorBy { kSpecies, kSpeed, kCoverage };

// Parses "species", "velocity" (speed |v|) or "coverage"; throws otherwise.
ColorBy parse_color_by(const std::string& text);

// The region shown, d_p. Particles whose sphere does not reach into it are
// not drawn.
struct Crop {
  double x0 = 0, x1 = 0, z0 = 0, z1 = 0;
};

// Parses "x0:x1,z0:z1"; throws naming the expected form.
Crop parse_crop(const std::string& text);

// RGB in [0, 1].
using Rgb = std::array<double, 3>;
inline constexpr Rgb kBulkBlue{0.16, 0.35, 0.85};
inline constexpr Rgb kLubricantYellow{1.0, 0.84, 0.0};
inline constexpr Rgb kBedGrey{0.55, 0.55, 0.55};
inline constexpr Rgb kBackgroundWhite{1.0, 1.0, 1.0};

// Share of the image width given to the colour bar when colouring by a value
// (velocity, coverage); the scene fills the rest.
inline constexpr double kColorBarFraction = 0.14;

struct RenderOptions {
  int width = 1600;  // pixels
  int height = 1200;
  std::optional<Crop> crop;  // default: box x extent, particle z extent
  ColorBy color_by = ColorBy::kSpecies;
  // Colour scale for kSpeed (|v|, d_p/tau) and kCoverage; unset = data range
  // (speed) or [0, 1] (coverage).
  std::optional<std::array<double, 2>> value_range;
  bool scale_bar = true;   // 1 d_p bar with label, bottom left
  bool time_label = true;  // "t = ... tau", top left
};

// Keeps one render window for a series of frames (the first render costs
// most of the time). Not thread-safe.
class XzRenderer {
 public:
  explicit XzRenderer(RenderOptions options);
  ~XzRenderer();
  XzRenderer(const XzRenderer&) = delete;
  XzRenderer& operator=(const XzRenderer&) = delete;

  // Draws frame and writes a PNG. `values` (aligned with frame.particles,
  // NaN = none: drawn in its species colour) is required for kCoverage and
  // ignored otherwise.
  void render_png(const io::Frame& frame, const std::filesystem::path& png,
                  const std::vector<double>& values = {});

 private:
  struct Pipeline;
  RenderOptions options_;
  std::unique_ptr<Pipeline> pipeline_;
};

}  // namespace powderflow::viz
