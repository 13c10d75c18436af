#include "viz/render.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "tests/viz/image_probe.h"
#include "tests/viz/test_frames.h"

namespace powderflow::viz {
namespace {

namespace fs = std::filesystem;
using testing::ImageProbe;
using testing::make_frame;

// Shading aside, a sphere's centre faces the head light: its colour is exact
// up to 8-bit rounding and anti-aliasing; 0.06 leaves room for both.
constexpr double kColourTolerance = 0.06;

fs::path temp_png(const std::string& name) {
  return fs::temp_directory_path() /
         ("powderflow_render_" + name + "_" + std::to_string(::getpid()) + ".png");
}

// Bulk sphere at (1, 1), radius 0.5; lubricant at (3, 1.5), radius 0.25,
// behind it in y a second bulk sphere that it must hide.
io::Frame two_sphere_scene() {
  return make_frame({{1.0, 1.0, 1.0, 0.5, io::kBulk},
                     {3.0, 0.5, 1.5, 0.25, io::kLubricant},
                     {3.0, 1.5, 1.5, 0.5, io::kBulk}},
                    3.0);
}

TEST(XzRenderer, SpheresHaveSpeciesColoursAtTheirCentres) {
  RenderOptions options;
  options.width = 400;
  options.height = 300;
  options.crop = Crop{0, 4, 0, 3};  // same aspect as the image: 100 pixels per d_p
  options.time_label = false;
  const fs::path png = temp_png("species");
  XzRenderer(options).render_png(two_sphere_scene(), png);

  const ImageProbe image(png);
  ASSERT_EQ(image.width(), 400);
  ASSERT_EQ(image.height(), 300);
  EXPECT_LT(image.distance(100, 100, kBulkBlue), kColourTolerance) << image.describe(100, 100);
  // The lubricant is nearer the camera (at -y) than the bulk sphere behind it.
  EXPECT_LT(image.distance(300, 150, kLubricantYellow), kColourTolerance) << image.describe(300, 150);
  // Outside the lubricant's radius (25 px) the bulk sphere behind shows.
  EXPECT_LT(image.distance(300, 150 + 35, kBulkBlue), 0.25) << image.describe(300, 185);
  EXPECT_LT(image.distance(200, 250, kBackgroundWhite), 1e-3) << image.describe(200, 250);
  // x to the right: nothing at the mirrored position of the bulk sphere.
  EXPECT_LT(image.distance(300, 75, kBackgroundWhite), 1e-3) << image.describe(300, 75);
  // The 1 d_p scale bar (black, bottom left, 100 px long) starts near 12 px.
  EXPECT_LT(image.distance(50, 13, {0, 0, 0}), 0.1) << image.describe(50, 13);
  EXPECT_LT(image.distance(12 + 100 + 8, 13, kBackgroundWhite), 1e-3) << image.describe(120, 13);
  fs::remove(png);
}

TEST(XzRenderer, CropLeavesOutSpheresOutsideIt) {
  RenderOptions options;
  options.width = 400;
  options.height = 300;
  // Crop narrower than the image aspect: the view spans x in [-1, 3] but
  // spheres not reaching into x < 2 are not drawn.
  options.crop = Crop{0, 2, 0, 3};
  options.scale_bar = false;
  options.time_label = false;
  const fs::path png = temp_png("crop");
  io::Frame frame = make_frame({{1.0, 1.0, 1.0, 0.5, io::kBulk}, {2.6, 0.0, 1.5, 0.25, io::kLubricant}});
  XzRenderer(options).render_png(frame, png);
  const ImageProbe image(png);
  // 100 px per d_p, x = -1 at the left edge.
  EXPECT_LT(image.distance(200, 100, kBulkBlue), kColourTolerance) << image.describe(200, 100);
  EXPECT_LT(image.distance(360, 150, kBackgroundWhite), 1e-3) << image.describe(360, 150);
  fs::remove(png);
}

TEST(XzRenderer, ImageHasTheAskedSizeAndColoursBySpeed) {
  RenderOptions options;
  options.width = 320;
  options.height = 480;
  options.color_by = ColorBy::kSpeed;
  options.value_range = std::array<double, 2>{0.0, 1.0};
  io::Frame frame = make_frame({{0.5, 1.0, 1.0, 0.5, io::kBulk}});
  frame.particles.vx[0] = 0.0;  // speed 0: the low end of the scale, blue (hue 0.667)
  frame.particles.vy[0] = 0.0;
  frame.particles.vz[0] = 0.0;
  // Height-limited view: 160 px per d_p; the colour bar takes a strip on the
  // right, so the sphere (radius 80 px) sits at the centre of the rest.
  options.crop = Crop{0, 1, 0, 3};
  options.time_label = false;
  options.scale_bar = false;
  const fs::path png = temp_png("speed");
  XzRenderer(options).render_png(frame, png);
  const ImageProbe image(png);
  EXPECT_EQ(image.width(), 320);
  EXPECT_EQ(image.height(), 480);
  const int centre = static_cast<int>(std::lround(320 * (1 - kColorBarFraction) / 2));
  EXPECT_LT(image.distance(centre, 160, {0, 0, 1}), kColourTolerance) << image.describe(centre, 160);
  // The colour bar: non-background pixels in the right-hand strip.
  int coloured = 0;
  for (int i = static_cast<int>(320 * (1 - kColorBarFraction)); i < 320; ++i) {
    for (int j = 100; j < 380; j += 10) coloured += image.distance(i, j, kBackgroundWhite) > 0.1;
  }
  EXPECT_GT(coloured, 0);
  fs::remove(png);
}

TEST(XzRenderer, CoverageWithoutValuesIsAClearError) {
  RenderOptions options;
  options.width = 64;
  options.height = 64;
  options.color_by = ColorBy::kCoverage;
  XzRenderer renderer(options);
  EXPECT_THROW(renderer.render_png(two_sphere_scene(), temp_png("nocoverage")), std::runtime_error);
}

TEST(ParseRenderOptions, AcceptsDocumentedFormsAndRejectsOthers) {
  const Crop c = parse_crop("0.5:10,-1:4.25");
  EXPECT_EQ(c.x0, 0.5);
  EXPECT_EQ(c.x1, 10);
  EXPECT_EQ(c.z0, -1);
  EXPECT_EQ(c.z1, 4.25);
  EXPECT_THROW(parse_crop("0:10"), std::runtime_error);
  EXPECT_THROW(parse_crop("5:1,0:1"), std::runtime_error);
  EXPECT_THROW(parse_crop("0:1,0:1x"), std::runtime_error);
  EXPECT_EQ(parse_color_by("velocity"), ColorBy::kSpeed);
  EXPECT_THROW(parse_color_by("colour"), std::runtime_error);
}

}  // namespace
}  // namespace powderflow::viz
