// H5MD trajectory throughput against a raw fwrite of the same bytes, in the
// same run: 100 frames of 100,000 particles (position, velocity, angular
// velocity) in a 5 x 5 x 10 d_p box. Usage:
//   bench_h5md_throughput [DIR] [FRAMES] [PARTICLES]
// Prints a Markdown table (docs/trajectory-format.md keeps one).
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "io/h5md_reader.h"
#include "io/h5md_writer.h"

namespace {

using powderflow::io::Frame;
using powderflow::io::H5mdReader;
using powderflow::io::H5mdWriter;
using powderflow::io::H5mdWriterOptions;
using powderflow::io::Precision;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// A flowing layer: uniform positions, a shear profile v_x(z) plus thermal
// noise, spinning lubricant. Frames advance positions by v dt.
struct FlowState {
  Frame frame;
  std::mt19937_64 rng{42};

  explicit FlowState(std::size_t n) {
    frame.box.lo = {0, 0, 0};
    frame.box.hi = {5, 5, 10};
    auto& p = frame.particles;
    p.resize(n);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::normal_distribution<double> g(0.0, 1.0);
    for (std::size_t i = 0; i < n; ++i) {
      p.id[i] = static_cast<std::int64_t>(i);
      p.species[i] = i % 100 == 0 ? powderflow::io::kBulk : powderflow::io::kLubricant;
      p.radius[i] = p.species[i] == powderflow::io::kBulk ? 0.5 * (0.85 + 0.3 * u(rng)) : 0.05;
      p.mass[i] = std::pow(2.0 * p.radius[i], 3);
      p.x[i] = 5.0 * u(rng);
      p.y[i] = 5.0 * u(rng);
      p.z[i] = 10.0 * u(rng);
      p.vx[i] = 0.5 * p.z[i] + 0.1 * g(rng);
      p.vy[i] = 0.1 * g(rng);
      p.vz[i] = 0.1 * g(rng);
      p.wx[i] = 5.0 * g(rng);
      p.wy[i] = 5.0 * g(rng);
      p.wz[i] = 5.0 * g(rng);
    }
  }

  void advance(std::int64_t step) {
    auto& p = frame.particles;
    const double dt = 0.1;
    for (std::size_t i = 0; i < p.size(); ++i) {
      p.x[i] = std::fmod(p.x[i] + p.vx[i] * dt + 5.0, 5.0);
      p.y[i] = std::fmod(p.y[i] + p.vy[i] * dt + 5.0, 5.0);
      p.z[i] = std::clamp(p.z[i] + p.vz[i] * dt, 0.0, 10.0);
    }
    frame.step = step;
    frame.time = dt * static_cast<double>(step);
  }
};

// Drops the file's pages from the page cache so the next read hits the disk.
void evict(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) return;
  ::fdatasync(fd);
  ::posix_fadvise(fd, 0, 0, POSIX_FADV_DONTNEED);
  ::close(fd);
}

void interleave(const std::vector<double>& a, const std::vector<double>& b, const std::vector<double>& c,
                std::vector<double>& out) {
  out.resize(3 * a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    out[3 * i] = a[i];
    out[3 * i + 1] = b[i];
    out[3 * i + 2] = c[i];
  }
}

struct Result {
  std::string name;
  double write_s = 0, read_warm_s = 0, read_cold_s = 0;
  std::uintmax_t bytes = 0;
};

Result bench_raw(const std::string& path, int frames, std::size_t n, bool fsync_each) {
  Result r;
  r.name = fsync_each ? "raw fwrite, fsync each frame" : "raw fwrite";
  FlowState s(n);
  std::vector<double> buf;
  auto t0 = Clock::now();
  {
    FILE* f = std::fopen(path.c_str(), "wb");
    if (f == nullptr) throw std::runtime_error("cannot write " + path);
    for (int k = 0; k < frames; ++k) {
      s.advance(k);
      const auto& p = s.frame.particles;
      for (auto [a, b, c] :
           {std::tuple{&p.x, &p.y, &p.z}, std::tuple{&p.vx, &p.vy, &p.vz}, std::tuple{&p.wx, &p.wy, &p.wz}}) {
        interleave(*a, *b, *c, buf);
        std::fwrite(buf.data(), sizeof(double), buf.size(), f);
      }
      if (fsync_each) {
        std::fflush(f);
        ::fsync(::fileno(f));
      }
    }
    std::fclose(f);
  }
  r.write_s = seconds_since(t0);
  r.bytes = std::filesystem::file_size(path);
  auto read_all = [&] {
    const auto t = Clock::now();
    FILE* f = std::fopen(path.c_str(), "rb");
    buf.resize(3 * n);
    Frame out = s.frame;
    auto& p = out.particles;
    for (int k = 0; k < frames; ++k) {
      for (auto [a, b, c] :
           {std::tuple{&p.x, &p.y, &p.z}, std::tuple{&p.vx, &p.vy, &p.vz}, std::tuple{&p.wx, &p.wy, &p.wz}}) {
        if (std::fread(buf.data(), sizeof(double), buf.size(), f) != buf.size()) {
          throw std::runtime_error("short read of " + path);
        }
        for (std::size_t i = 0; i < n; ++i) {
          (*a)[i] = buf[3 * i];
          (*b)[i] = buf[3 * i + 1];
          (*c)[i] = buf[3 * i + 2];
        }
      }
    }
    std::fclose(f);
    return seconds_since(t);
  };
  r.read_warm_s = read_all();
  evict(path);
  r.read_cold_s = read_all();
  std::filesystem::remove(path);
  return r;
}

Result bench_h5md(const std::string& path, int frames, std::size_t n, int compression, Precision precision,
                  bool fsync) {
  Result r;
  r.name = std::string("H5MD ") + (precision == Precision::kFloat32 ? "float32" : "float64") + ", deflate " +
           std::to_string(compression) + (fsync ? ", fsync each flush" : "");
  FlowState s(n);
  H5mdWriterOptions o;
  o.compression = compression;
  o.precision = precision;
  o.flush_every = 1;
  o.fsync = fsync;
  o.overwrite = true;
  auto t0 = Clock::now();
  {
    H5mdWriter w(path, powderflow::io::SceneRecord{}, s.frame, o);
    for (int k = 0; k < frames; ++k) {
      s.advance(k);
      w.append(s.frame);
    }
    w.close();
  }
  r.write_s = seconds_since(t0);
  r.bytes = std::filesystem::file_size(path);
  auto read_all = [&] {
    const auto t = Clock::now();
    H5mdReader reader(path);
    double checksum = 0;
    for (std::size_t k = 0; k < reader.num_frames(); ++k) checksum += reader.read_frame(k).particles.z[0];
    if (reader.num_frames() != static_cast<std::size_t>(frames) || std::isnan(checksum)) {
      throw std::runtime_error("read back the wrong number of frames from " + path);
    }
    return seconds_since(t);
  };
  r.read_warm_s = read_all();
  evict(path);
  r.read_cold_s = read_all();
  std::filesystem::remove(path);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string dir = argc > 1 ? argv[1] : std::filesystem::temp_directory_path().string();
    const int frames = argc > 2 ? std::stoi(argv[2]) : 100;
    const std::size_t n = argc > 3 ? std::stoul(argv[3]) : 100000;
    const std::string raw = dir + "/bench_h5md_raw.bin", h5 = dir + "/bench_h5md.h5";
    // The payload the engine hands over: 3 vectors x 3 float64 per particle per frame.
    const double payload_mb = frames * static_cast<double>(n) * 9 * 8 / 1e6;

    std::vector<Result> results;
    results.push_back(bench_raw(raw, frames, n, false));
    results.push_back(bench_raw(raw, frames, n, true));
    results.push_back(bench_h5md(h5, frames, n, 0, Precision::kFloat64, false));
    results.push_back(bench_h5md(h5, frames, n, 0, Precision::kFloat64, true));
    results.push_back(bench_h5md(h5, frames, n, 1, Precision::kFloat64, false));
    results.push_back(bench_h5md(h5, frames, n, 0, Precision::kFloat32, false));
    results.push_back(bench_h5md(h5, frames, n, 1, Precision::kFloat32, false));

    std::printf(
        "%d frames x %zu particles x (position, velocity, angular velocity): %.0f MB of "
        "float64 payload; flush after every frame\n\n",
        frames, n, payload_mb);
    std::printf(
        "| variant | write s | write MB/s | read s (cached) | read MB/s (cached) | "
        "read s (cold) | read MB/s (cold) | file MB | file / payload |\n");
    std::printf("| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
    for (const Result& r : results) {
      std::printf("| %s | %.2f | %.0f | %.2f | %.0f | %.2f | %.0f | %.0f | %.2f |\n", r.name.c_str(),
                  r.write_s, payload_mb / r.write_s, r.read_warm_s, payload_mb / r.read_warm_s, r.read_cold_s,
                  payload_mb / r.read_cold_s, static_cast<double>(r.bytes) / 1e6,
                  static_cast<double>(r.bytes) / 1e6 / payload_mb);
    }
    std::printf(
        "\nMB/s = float64 payload MB / wall seconds (file bytes differ for float32 and "
        "deflate). Cold reads follow fdatasync + POSIX_FADV_DONTNEED on the file.\n");
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_h5md_throughput: %s\n", e.what());
    return 1;
  }
}
