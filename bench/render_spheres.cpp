// Render time of `powderflow render` at the paper's largest lubricant load:
// N_r = 600 gives 120,000 spheres (200 bulk of radius ~0.5, 119,800
// lubricant of radius 0.05) in a 5 x 5 x 10 d_p box, drawn at 1600x1200.
// Usage: bench_render_spheres [OUT_DIR] (writes bench_render_K.png there).
#include <chrono>
#include <filesystem>
#include <iostream>
#include <random>

#include "viz/render.h"

int main(int argc, char** argv) {
  using namespace powderflow;
  const std::filesystem::path out = argc > 1 ? argv[1] : std::filesystem::temp_directory_path();
  constexpr std::size_t kBulk = 200, kLubricant = 119'800;
  io::Frame frame;
  frame.box.hi = {5, 5, 10};
  frame.particles.resize(kBulk + kLubricant);
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto& p = frame.particles;
  auto place = [&] {
    for (std::size_t i = 0; i < p.size(); ++i) {
      p.x[i] = 5 * unit(rng);
      p.y[i] = 5 * unit(rng);
      p.z[i] = 10 * unit(rng);
    }
  };
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.id[i] = static_cast<std::int64_t>(i);
    const bool bulk = i < kBulk;
    p.species[i] = bulk ? io::kBulk : io::kLubricant;
    p.radius[i] = bulk ? 0.5 * (1 + 0.15 * (unit(rng) - 0.5)) : 0.05;
  }
  const auto t0 = std::chrono::steady_clock::now();
  viz::RenderOptions options;  // 1600x1200, species colours, scale bar
  viz::XzRenderer renderer(options);
  const auto t1 = std::chrono::steady_clock::now();
  std::cout << "set-up (Xvfb if needed, window): " << std::chrono::duration<double>(t1 - t0).count()
            << " s\n";
  for (int k = 0; k < 4; ++k) {
    place();
    const auto start = std::chrono::steady_clock::now();
    renderer.render_png(frame, out / ("bench_render_" + std::to_string(k) + ".png"));
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::cout << "frame " << k << ": " << p.size() << " spheres, " << options.width << "x" << options.height
              << ": " << s << " s (render + PNG)\n";
  }
  return 0;
}
