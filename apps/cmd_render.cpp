// powderflow render: off-screen x–z snapshots of a trajectory (Fig. 3 style).
#include <boost/program_options.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>

#include "apps/command_line.h"
#include "apps/commands.h"
#include "apps/frame_selection.h"
#include "apps/output_guard.h"
#include "io/h5md_reader.h"
#include "viz/frame_csv.h"
#include "viz/render.h"

namespace po = boost::program_options;
namespace fs = std::filesystem;

namespace powderflow::apps {
namespace {

// snap.png -> snap_0001.png for the n-th image (1-based) of a series.
fs::path series_name(const fs::path& png, std::size_t n) {
  char suffix[32];
  std::snprintf(suffix, sizeof suffix, "_%04zu", n);
  fs::path p = png;
  p.replace_filename(png.stem().string() + suffix +
                     (png.has_extension() ? png.extension().string() : ".png"));
  return p;
}

void parse_size(const std::string& text, viz::RenderOptions& options) {
  char tail = 0;
  if (std::sscanf(text.c_str(), "%dx%d%c", &options.width, &options.height, &tail) != 2) {
    throw std::runtime_error("--size: expected WxH in pixels, e.g. 1600x1200, got '" + text + "'");
  }
}

}  // namespace

int cmd_render(const Args& args) {
  po::options_description opts(
      "powderflow render TRAJ.h5 (--frame k | --frames a:b [--every K]) -o snap.png [options]\n"
      "x–z view seen from -y (x right, z up), true radii; bulk blue, lubricant yellow, bed grey.\n"
      "A series writes snap_0001.png, snap_0002.png, ... Starts its own Xvfb if there is no X display");
  std::string trajectory, output, crop, size, color_by, coverage;
  std::size_t every = 1;
  opts.add_options()("help,h", "this help")("trajectory", po::value(&trajectory), "H5MD trajectory")(
      "frame", po::value<long>(), "one frame (0-based; negative counts from the end, -1 = last); default the last")(
      "frames", po::value<std::string>(), "frames a:b (0-based, b excluded; a: or :b)")(
      "every", po::value(&every)->default_value(1), "every K-th frame of the range")(
      "output,o", po::value(&output)->default_value("snap.png"), "PNG file")("force", "overwrite existing images")(
      "crop", po::value(&crop), "region x0:x1,z0:z1 in d_p; default box x extent, all z")(
      "size", po::value(&size)->default_value("1600x1200"), "image WxH, pixels")(
      "color-by", po::value(&color_by)->default_value("species"), "species, velocity (|v|) or coverage")(
      "range", po::value<std::string>(), "colour scale lo:hi for velocity/coverage")(
      "coverage", po::value(&coverage),
      "per-particle CSV with columns id,coverage and frame, step or time (analyze: coverage_particles.csv)")(
      "no-scale-bar", "omit the 1 d_p scale bar")("no-time", "omit the time label");
  const auto parsed = parse_options(args, opts, "trajectory", 1);
  if (!parsed) return 0;
  const po::variables_map& vm = *parsed;
  if (trajectory.empty())
    throw std::runtime_error("expected a trajectory: powderflow render TRAJ.h5 --frame k -o snap.png");
  if (vm.count("frame") && vm.count("frames")) throw std::runtime_error("give --frame or --frames, not both");

  viz::RenderOptions options;
  parse_size(size, options);
  options.color_by = viz::parse_color_by(color_by);
  if (!crop.empty()) options.crop = viz::parse_crop(crop);
  if (vm.count("range")) {
    const std::string text = vm["range"].as<std::string>();
    std::array<double, 2> r{};
    char tail = 0;
    if (std::sscanf(text.c_str(), "%lf:%lf%c", &r[0], &r[1], &tail) != 2 || !(r[0] < r[1])) {
      throw std::runtime_error("--range: expected lo:hi with lo < hi, got '" + text + "'");
    }
    options.value_range = r;
  }
  options.scale_bar = vm.count("no-scale-bar") == 0;
  options.time_label = vm.count("no-time") == 0;
  if (options.color_by == viz::ColorBy::kCoverage && coverage.empty()) {
    throw std::runtime_error("--color-by coverage needs --coverage CSV (from powderflow analyze)");
  }
  std::optional<viz::FrameCsv> coverage_csv;
  if (!coverage.empty()) coverage_csv.emplace(coverage, std::vector<std::string>{"id", "coverage"});

  const io::H5mdReader reader(trajectory);
  if (reader.num_frames() == 0) throw std::runtime_error(trajectory + " has no frames");
  std::vector<std::size_t> selected;
  const bool series = vm.count("frames") > 0;
  if (series) {
    selected = select_frames(vm["frames"].as<std::string>(), every, reader.num_frames());
  } else {
    const long n = static_cast<long>(reader.num_frames());
    const long asked = vm.count("frame") ? vm["frame"].as<long>() : -1;
    const long k_signed = asked < 0 ? n + asked : asked;
    if (k_signed < 0 || k_signed >= n) {
      throw std::runtime_error("--frame " + std::to_string(asked) + ": the trajectory has " + std::to_string(n) +
                               " frames (0.." + std::to_string(n - 1) + ", or -1 for the last)");
    }
    const auto k = static_cast<std::size_t>(k_signed);
    selected = select_frames(std::to_string(k), 1, reader.num_frames());
  }

  {
    std::vector<fs::path> outputs;
    for (std::size_t n = 0; n < selected.size(); ++n) {
      outputs.push_back(series ? series_name(output, n + 1) : fs::path(output));
    }
    refuse_existing(outputs, vm.count("force") > 0);
  }
  viz::XzRenderer renderer(options);
  for (std::size_t n = 0; n < selected.size(); ++n) {
    const auto start = std::chrono::steady_clock::now();
    const io::Frame frame = reader.read_frame(selected[n]);
    std::vector<double> values;
    if (coverage_csv) values = viz::particle_values(*coverage_csv, selected[n], frame);
    const fs::path png = series ? series_name(output, n + 1) : fs::path(output);
    renderer.render_png(frame, png, values);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::cout << "frame " << selected[n] << " (t = " << frame.time << " tau, " << frame.particles.size()
              << " particles) -> " << png.string() << " in " << seconds << " s\n";
  }
  return 0;
}

}  // namespace powderflow::apps
