#include "io/h5md_writer.h"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <sstream>

#include "io/h5md_reader.h"
#include "tests/io/h5md_test_frames.h"

namespace powderflow::io {
namespace {

using test::frame_difference;
using test::make_checkpoint;
using test::make_frame;

SceneRecord sample_scene() {
  return SceneRecord{"chute.ini",
                     "[run]\nduration = 3\n",
                     {"run.duration=3", "fill.fill_height=5"},
                     "[run]\nduration = 3\ntime_step = 1e-05\n"};
}

H5mdWriterOptions options(int compression = 0, Precision precision = Precision::kFloat64) {
  H5mdWriterOptions o;
  o.compression = compression;
  o.precision = precision;
  o.flush_every = 1;
  return o;
}

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

TEST(H5mdWriter, RoundTripIsBitwiseForFloat64) {
  test::TempDir dir("h5md_roundtrip");
  const std::string path = dir.file("run.h5");
  const std::size_t n = 257;
  {
    H5mdWriter w(path, sample_scene(), make_frame(n, 0), options(1));
    for (int k = 0; k < 5; ++k) w.append(make_frame(n, 100 * k));
    for (int k = 0; k < 8; ++k) w.append_observables(50 * k, 0.05 * k, 1.0 / (k + 1), 3 * k * k);
    w.set_steady_state_time(0.25);
    EXPECT_EQ(w.num_frames(), 5u);
    EXPECT_EQ(w.last_step(), 400);
    w.close();
  }
  H5mdReader r(path);
  ASSERT_EQ(r.num_frames(), 5u);
  EXPECT_EQ(r.num_particles(), n);
  EXPECT_EQ(r.steps(), (std::vector<std::int64_t>{0, 100, 200, 300, 400}));
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(frame_difference(r.read_frame(k), make_frame(n, 100 * k)), "") << "frame " << k;
  }
  EXPECT_EQ(r.species_names(), (std::vector<std::string>{"bulk", "lubricant", "bed"}));
  EXPECT_EQ(r.precision(), Precision::kFloat64);
  EXPECT_EQ(r.compression(), 1);
  const SceneRecord s = sample_scene();
  EXPECT_EQ(r.scene().source, s.source);
  EXPECT_EQ(r.scene().text, s.text);
  EXPECT_EQ(r.scene().overrides, s.overrides);
  EXPECT_EQ(r.scene().resolved, s.resolved);
  const TimeSeries ke = r.kinetic_energy();
  ASSERT_EQ(ke.value.size(), 8u);
  for (int k = 0; k < 8; ++k) {
    EXPECT_EQ(ke.step[k], 50 * k);
    EXPECT_EQ(ke.time[k], 0.05 * k);
    EXPECT_EQ(ke.value[k], 1.0 / (k + 1));
  }
  const auto crossings = r.drain_crossings();
  ASSERT_TRUE(crossings.has_value());
  EXPECT_EQ(crossings->step, ke.step);
  EXPECT_EQ(crossings->time, ke.time);
  ASSERT_EQ(crossings->value.size(), 8u);
  for (int k = 0; k < 8; ++k) EXPECT_EQ(crossings->value[k], 3 * k * k);
  ASSERT_TRUE(r.steady_state_time().has_value());
  EXPECT_EQ(*r.steady_state_time(), 0.25);
  EXPECT_FALSE(r.has_checkpoint());
  EXPECT_EQ(r.format_version(),
            std::to_string(kTrajectoryFormatMajor) + "." + std::to_string(kTrajectoryFormatMinor));
}

TEST(H5mdWriter, FileFollowsH5mdLayout) {
  test::TempDir dir("h5md_layout");
  const std::string path = dir.file("run.h5");
  const std::size_t n = 10;
  {
    H5mdWriter w(path, sample_scene(), make_frame(n, 0), options(1));
    w.append(make_frame(n, 0));
    w.append(make_frame(n, 7));
  }
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  int version[2] = {0, 0};
  const hid_t a = H5Aopen_by_name(f, "/h5md", "version", H5P_DEFAULT, H5P_DEFAULT);
  H5Aread(a, H5T_NATIVE_INT, version);
  H5Aclose(a);
  EXPECT_EQ(version[0], 1);
  EXPECT_EQ(version[1], 1);
  for (const char* attr : {"name"}) {
    EXPECT_GT(H5Aexists_by_name(f, "/h5md/author", attr, H5P_DEFAULT), 0);
    EXPECT_GT(H5Aexists_by_name(f, "/h5md/creator", attr, H5P_DEFAULT), 0);
  }
  EXPECT_GT(H5Aexists_by_name(f, "/h5md/creator", "version", H5P_DEFAULT), 0);
  EXPECT_GT(H5Aexists_by_name(f, "/particles/all/box", "dimension", H5P_DEFAULT), 0);
  EXPECT_GT(H5Aexists_by_name(f, "/particles/all/box", "boundary", H5P_DEFAULT), 0);

  // value is [frames][N][3], one frame per chunk.
  const hid_t v = H5Dopen2(f, "/particles/all/position/value", H5P_DEFAULT);
  const hid_t space = H5Dget_space(v);
  hsize_t dims[3] = {0, 0, 0}, max_dims[3] = {0, 0, 0}, chunk[3] = {0, 0, 0};
  ASSERT_EQ(H5Sget_simple_extent_dims(space, dims, max_dims), 3);
  EXPECT_EQ(dims[0], 2u);
  EXPECT_EQ(dims[1], n);
  EXPECT_EQ(dims[2], 3u);
  EXPECT_EQ(max_dims[0], H5S_UNLIMITED);
  const hid_t dcpl = H5Dget_create_plist(v);
  ASSERT_EQ(H5Pget_chunk(dcpl, 3, chunk), 3);
  EXPECT_EQ(chunk[0], 1u);
  EXPECT_EQ(chunk[1], n);
  H5Pclose(dcpl);
  H5Sclose(space);
  H5Dclose(v);

  // velocity and angular velocity share position's step and time (hard links).
  auto address = [&](const char* p) {
    H5O_info_t info;
    H5Oget_info_by_name(f, p, &info, H5P_DEFAULT);
    return info.addr;
  };
  for (const char* name : {"step", "time"}) {
    const auto pos = address((std::string("/particles/all/position/") + name).c_str());
    EXPECT_EQ(address((std::string("/particles/all/velocity/") + name).c_str()), pos);
    EXPECT_EQ(address((std::string("/particles/all/angular_velocity/") + name).c_str()), pos);
  }
  for (const char* p :
       {"/particles/all/id", "/particles/all/species", "/particles/all/radius", "/particles/all/mass",
        "/particles/all/box/edges", "/particles/all/box/lower_corner", "/observables/kinetic_energy/value",
        "/parameters/scene_text", "/parameters/resolved_scene"}) {
    EXPECT_GT(H5Lexists(f, p, H5P_DEFAULT), 0) << p;
  }
  H5Fclose(f);
}

TEST(H5mdWriter, Float32StoresTheNearestFloat) {
  test::TempDir dir("h5md_float32");
  const std::size_t n = 100;
  constexpr int kFrames = 10;
  const Frame written = make_frame(n, 0);
  for (Precision precision : {Precision::kFloat32, Precision::kFloat64}) {
    const std::string path = dir.file(precision == Precision::kFloat32 ? "f32.h5" : "f64.h5");
    H5mdWriter w(path, sample_scene(), written, options(0, precision));
    for (int k = 0; k < kFrames; ++k) {
      Frame f = written;
      f.step = k;
      w.append(f);
    }
    w.close();
  }
  H5mdReader r(dir.file("f32.h5"));
  EXPECT_EQ(r.precision(), Precision::kFloat32);
  const Frame f = r.read_frame(0);
  double max_error = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(f.particles.x[i], static_cast<double>(static_cast<float>(written.particles.x[i])));
    EXPECT_EQ(f.particles.vz[i], static_cast<double>(static_cast<float>(written.particles.vz[i])));
    EXPECT_EQ(f.particles.wy[i], static_cast<double>(static_cast<float>(written.particles.wy[i])));
    max_error = std::max(max_error, std::abs(f.particles.z[i] - written.particles.z[i]));
  }
  // Half an ulp of float at |z| < 16 is 2^-21 ~ 4.8e-7.
  EXPECT_LE(max_error, std::ldexp(1.0, -21));
  EXPECT_GT(max_error, 0.0);
  // The time-independent arrays stay float64.
  EXPECT_TRUE(test::bitwise_equal(f.particles.radius, written.particles.radius));
  // Frames x 3 series x N x 3 values at 4 bytes instead of 8; metadata aside.
  const double saved = static_cast<double>(std::filesystem::file_size(dir.file("f64.h5"))) -
                       static_cast<double>(std::filesystem::file_size(dir.file("f32.h5")));
  EXPECT_GT(saved, 0.9 * kFrames * 3 * n * 3 * 4);
}

TEST(H5mdWriter, CompressionShrinksCompressibleFramesAndKeepsValues) {
  test::TempDir dir("h5md_compression");
  const std::size_t n = 4000;
  // A settled packing: particles on a lattice, at rest; compresses well.
  Frame lattice = make_frame(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    lattice.particles.x[i] = 0.5 * static_cast<double>(i % 10);
    lattice.particles.y[i] = 0.5 * static_cast<double>((i / 10) % 10);
    lattice.particles.z[i] = 0.5 * static_cast<double>(i / 100);
    lattice.particles.vx[i] = lattice.particles.vy[i] = lattice.particles.vz[i] = 0.0;
    lattice.particles.wx[i] = lattice.particles.wy[i] = lattice.particles.wz[i] = 0.0;
  }
  for (int level : {0, 1}) {
    H5mdWriter w(dir.file("c" + std::to_string(level) + ".h5"), sample_scene(), lattice, options(level));
    for (int k = 0; k < 4; ++k) {
      lattice.step = k;
      w.append(lattice);
    }
  }
  const auto raw = std::filesystem::file_size(dir.file("c0.h5"));
  const auto packed = std::filesystem::file_size(dir.file("c1.h5"));
  // 4 frames x 3 series x 4000 x 3 doubles = 1.15 MB of values.
  EXPECT_GT(raw, 4u * 3 * n * 3 * 8);
  EXPECT_LT(packed * 5, raw);
  H5mdReader r(dir.file("c1.h5"));
  EXPECT_EQ(r.compression(), 1);
  EXPECT_EQ(H5mdReader(dir.file("c0.h5")).compression(), 0);
  EXPECT_EQ(frame_difference(r.read_frame(3), lattice), "");
}

TEST(H5mdWriter, RefusesToOverwriteAnExistingFile) {
  test::TempDir dir("h5md_overwrite");
  const std::string path = dir.file("run.h5");
  {
    H5mdWriter w(path, sample_scene(), make_frame(5, 0), options());
    w.append(make_frame(5, 0));
  }
  const std::string before = file_bytes(path);
  try {
    H5mdWriter again(path, sample_scene(), make_frame(5, 0), options());
    FAIL() << "overwrote an existing file";
  } catch (const H5mdError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--force"), std::string::npos) << e.what();
  }
  EXPECT_EQ(file_bytes(path), before);
  EXPECT_EQ(H5mdReader(path).num_frames(), 1u);

  // A file that is not ours is not touched either.
  const std::string notes = dir.file("notes.txt");
  std::ofstream(notes) << "precious\n";
  EXPECT_THROW(H5mdWriter(notes, sample_scene(), make_frame(5, 0), options()), H5mdError);
  EXPECT_EQ(file_bytes(notes), "precious\n");

  H5mdWriterOptions force = options();
  force.overwrite = true;
  {
    H5mdWriter w(path, sample_scene(), make_frame(8, 0), force);
    w.append(make_frame(8, 1));
    w.append(make_frame(8, 2));
  }
  H5mdReader r(path);
  EXPECT_EQ(r.num_frames(), 2u);
  EXPECT_EQ(r.num_particles(), 8u);
}

TEST(H5mdWriter, RejectsFramesThatDoNotFitTheTrajectory) {
  test::TempDir dir("h5md_reject");
  const std::string path = dir.file("run.h5");
  H5mdWriter w(path, sample_scene(), make_frame(6, 0), options());
  w.append(make_frame(6, 10));
  EXPECT_THROW(w.append(make_frame(7, 20)), H5mdError);  // particle count
  EXPECT_THROW(w.append(make_frame(6, 10)), H5mdError);  // step not increasing
  Frame moved = make_frame(6, 30);
  moved.box.hi[2] = 20.0;
  EXPECT_THROW(w.append(moved), H5mdError);  // box
  Frame shuffled = make_frame(6, 40);
  std::swap(shuffled.particles.id[0], shuffled.particles.id[1]);
  EXPECT_THROW(w.append(shuffled), H5mdError);  // id order
  Frame bad_species = make_frame(6, 0);
  bad_species.particles.species[2] = 7;
  EXPECT_THROW(H5mdWriter(dir.file("bad.h5"), sample_scene(), bad_species, options()), H5mdError);
  EXPECT_FALSE(std::filesystem::exists(dir.file("bad.h5")));
  w.append(make_frame(6, 50));
  w.close();
  EXPECT_THROW(w.append(make_frame(6, 60)), H5mdError);  // closed
  H5mdReader r(path);
  ASSERT_EQ(r.num_frames(), 2u);
  EXPECT_EQ(frame_difference(r.read_frame(1), make_frame(6, 50)), "");
}

TEST(H5mdWriter, CheckpointRoundTripAlternatesSlots) {
  test::TempDir dir("h5md_checkpoint");
  const std::string path = dir.file("run.h5");
  const std::size_t n = 50;
  H5mdWriter w(path, sample_scene(), make_frame(n, 0), options());
  // Contact counts 3 + 11 (step % 7): grow, then shrink in the same slot.
  for (std::int64_t step : {1, 5, 2, 6, 3}) {
    const Checkpoint written = make_checkpoint(n, step);
    w.write_checkpoint(written);
    H5mdReader r(path);  // a second reader of the live file (SWMR)
    ASSERT_TRUE(r.has_checkpoint());
    const Checkpoint read = r.read_checkpoint();
    EXPECT_EQ(frame_difference(read.frame, written.frame), "") << "step " << step;
    EXPECT_EQ(read.history.id_i, written.history.id_i);
    EXPECT_EQ(read.history.id_j, written.history.id_j);
    EXPECT_TRUE(test::bitwise_equal(read.history.sx, written.history.sx));
    EXPECT_TRUE(test::bitwise_equal(read.history.sz, written.history.sz));
    EXPECT_EQ(read.engine_state, written.engine_state);
    EXPECT_EQ(read.engine_state.size(), written.engine_state.size());
  }
}

TEST(H5mdWriter, SteadyStateTimeCanBeUnsetOrSet) {
  test::TempDir dir("h5md_steady");
  const std::string path = dir.file("run.h5");
  H5mdWriter w(path, sample_scene(), make_frame(3, 0), options());
  EXPECT_FALSE(H5mdReader(path).steady_state_time().has_value());
  w.set_steady_state_time(4.5);
  w.flush();
  EXPECT_EQ(H5mdReader(path).steady_state_time().value_or(-1.0), 4.5);
  w.set_steady_state_time(std::nan(""));
  w.close();
  EXPECT_FALSE(H5mdReader(path).steady_state_time().has_value());
}

TEST(H5mdWriter, OpenAppendContinuesAfterTheLastFrame) {
  test::TempDir dir("h5md_append");
  const std::string path = dir.file("run.h5");
  const std::size_t n = 40;
  {
    H5mdWriter w(path, sample_scene(), make_frame(n, 0), options(1, Precision::kFloat32));
    for (int k = 0; k < 3; ++k) w.append(make_frame(n, k));
    w.append_observables(0, 0.0, 2.0, 5);
  }
  {
    H5mdWriter w = H5mdWriter::open_append(path, options());
    EXPECT_EQ(w.num_frames(), 3u);
    EXPECT_EQ(w.last_step(), 2);
    EXPECT_THROW(w.append(make_frame(n, 2)), H5mdError);
    w.append(make_frame(n, 3));
    w.append(make_frame(n, 4));
    w.append_observables(4, 0.004, 1.0, 9);
  }
  H5mdReader r(path);
  ASSERT_EQ(r.num_frames(), 5u);
  EXPECT_EQ(r.precision(), Precision::kFloat32);  // kept from the file
  for (int k = 0; k < 5; ++k) {
    const Frame f = r.read_frame(k);
    EXPECT_EQ(f.step, k);
    EXPECT_EQ(f.particles.y[7], static_cast<double>(static_cast<float>(make_frame(n, k).particles.y[7])));
  }
  EXPECT_EQ(r.kinetic_energy().value, (std::vector<double>{2.0, 1.0}));
  EXPECT_EQ(r.drain_crossings().value().value, (std::vector<double>{5, 9}));
  EXPECT_THROW(H5mdWriter::open_append(dir.file("missing.h5")), H5mdError);
}

// A format 1.0 file has no /observables/drain_crossings, and SWMR cannot add
// it: appending goes on without it, and the reader says there is none.
TEST(H5mdWriter, AFileWithoutDrainCrossingsIsAppendedToWithoutThem) {
  test::TempDir dir("h5md_append_1_0");
  const std::string path = dir.file("run.h5");
  const std::size_t n = 12;
  {
    H5mdWriter w(path, sample_scene(), make_frame(n, 0), options(1));
    w.append(make_frame(n, 0));
    w.append_observables(0, 0.0, 2.0, 1);
  }
  {
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    ASSERT_GE(H5Ldelete(f, "/observables/drain_crossings", H5P_DEFAULT), 0);
    H5Fclose(f);
  }
  ASSERT_FALSE(H5mdReader(path).drain_crossings().has_value());
  {
    H5mdWriter w = H5mdWriter::open_append(path, options());
    w.append(make_frame(n, 1));
    w.append_observables(1, 0.001, 1.5, 2);
  }
  const H5mdReader r(path);
  EXPECT_EQ(r.num_frames(), 2u);
  EXPECT_EQ(r.kinetic_energy().value, (std::vector<double>{2.0, 1.5}));
  EXPECT_FALSE(r.drain_crossings().has_value());
}

// A SIGKILL can cut a write() between two memory pages, never inside one, and
// HDF5 rewrites object headers in place at every flush: a header straddling a
// 4 KiB page boundary can be left half old, half new (checksum wrong, file
// unreadable; H5mdCrash found it). The writer's paged file-space aggregation
// keeps every header inside one page. (Headers with continuation chunks are
// skipped: the API gives their total size, not where each chunk lies.)
TEST(H5mdWriter, NoObjectHeaderStraddlesAPageBoundary) {
  test::TempDir dir("h5md_pages");
  int checked = 0;
  for (const std::size_t n : {10u, 257u, 3000u}) {
    for (const int compression : {0, 1}) {
      const std::string path = dir.file("pages.h5");
      {
        H5mdWriter w(path, sample_scene(), make_frame(n, 0), options(compression));
        for (int k = 0; k < 12; ++k) {
          w.append(make_frame(n, k));
          w.append_observables(k, 1e-3 * k, 1.0, k);
          if (k % 5 == 4) w.write_checkpoint(make_checkpoint(n, k));
        }
      }
      const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
      ASSERT_GE(f, 0);
      struct Visit {
        std::vector<std::string> straddling;
        int single_chunk = 0;
      } visit;
      const auto each = [](hid_t loc, const char* name, const H5O_info_t*, void* data) -> herr_t {
        H5O_info_t info;
        if (H5Oget_info_by_name2(loc, name, &info, H5O_INFO_BASIC | H5O_INFO_HDR, H5P_DEFAULT) < 0) return -1;
        auto& v = *static_cast<Visit*>(data);
        if (info.hdr.nchunks != 1) return 0;
        ++v.single_chunk;
        const haddr_t first = info.addr, last = info.addr + info.hdr.space.total - 1;
        if (first / 4096 != last / 4096) {
          v.straddling.push_back(std::string(name) + " [" + std::to_string(first) + ", " +
                                 std::to_string(last) + "]");
        }
        return 0;
      };
      EXPECT_GE(H5Ovisit2(f, H5_INDEX_NAME, H5_ITER_NATIVE, each, &visit, H5O_INFO_BASIC), 0);
      H5Fclose(f);
      EXPECT_GT(visit.single_chunk, 40);
      checked += visit.single_chunk;
      std::string list;
      for (const auto& s : visit.straddling) list += "\n  " + s;
      EXPECT_TRUE(visit.straddling.empty())
          << n << " particles, compression " << compression << ": headers across a page boundary:" << list;
      std::filesystem::remove(path);
    }
  }
  EXPECT_GT(checked, 240);
}

// ---------------------------------------------------------------------------
// Crash safety: a child writes frames, kinetic energy and checkpoints and
// reports through a pipe what it has flushed; the parent kills it with
// SIGKILL at random moments (some right as a flush or a checkpoint begins)
// and checks that everything reported is readable and correct.

enum Record : std::int64_t { kFlushing = 1, kFlushed = 2, kCheckpointing = 3, kCheckpointed = 4 };
constexpr std::size_t kCrashParticles = 3000;
constexpr int kCheckpointEvery = 5;

void send(int fd, Record type, std::int64_t v) {
  const std::int64_t rec[2] = {type, v};
  // 16 bytes < PIPE_BUF: atomic.
  if (::write(fd, rec, sizeof rec) != sizeof rec) _exit(3);
}

[[noreturn]] void crash_child(const std::string& path, int fd, std::int64_t flush_every, int compression) {
  try {
    H5mdWriterOptions o;
    o.compression = compression;
    o.flush_every = flush_every;
    H5mdWriter w(path, sample_scene(), make_frame(kCrashParticles, 0), o);
    for (std::int64_t k = 0; k < 100000; ++k) {
      w.append_observables(k, 1e-3 * k, test::value(k, 0, 15), 7 * k);
      const bool flushes = (k + 1) % flush_every == 0;
      if (flushes) send(fd, kFlushing, k + 1);
      w.append(make_frame(kCrashParticles, k));
      if (flushes) send(fd, kFlushed, k + 1);
      if (k % kCheckpointEvery == kCheckpointEvery - 1) {
        send(fd, kCheckpointing, k);
        w.write_checkpoint(make_checkpoint(kCrashParticles, k));
        send(fd, kCheckpointed, k);
      }
    }
  } catch (...) {
    _exit(2);
  }
  _exit(0);
}

struct CrashReport {
  std::int64_t flushed = 0, checkpointed = -1, checkpoint_begun = -1;
};

void absorb(const std::int64_t rec[2], CrashReport& r) {
  if (rec[0] == kFlushed) r.flushed = rec[1];
  if (rec[0] == kCheckpointing) r.checkpoint_begun = rec[1];
  if (rec[0] == kCheckpointed) r.checkpointed = rec[1];
}

// Reads one record, waiting until `deadline`; false on timeout or EOF.
bool next_record(int fd, std::chrono::steady_clock::time_point deadline, std::int64_t rec[2]) {
  std::size_t got = 0;
  while (got < 2 * sizeof(std::int64_t)) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(std::max<std::int64_t>(left.count(), 0))) <= 0) return false;
    const ssize_t r = ::read(fd, reinterpret_cast<char*>(rec) + got, 2 * sizeof(std::int64_t) - got);
    if (r <= 0) return false;
    got += static_cast<std::size_t>(r);
  }
  return true;
}

TEST(H5mdCrash, SigkillLeavesEveryFlushedFrameReadable) {
  test::TempDir dir("h5md_crash");
  std::mt19937 rng(20261212);
  // POWDERFLOW_CRASH_KILLS=5000 makes it a stress run (docs/reliability.md).
  const char* kills = std::getenv("POWDERFLOW_CRASH_KILLS");
  const int kRepeats = kills ? std::max(24, std::atoi(kills)) : 24;
  int killed_during_flush = 0, killed_during_checkpoint = 0;
  std::int64_t reported_total = 0, readable_total = 0, checkpoints_checked = 0;
  for (int rep = 0; rep < kRepeats; ++rep) {
    const std::string path = dir.file("crash_" + std::to_string(rep) + ".h5");
    const std::int64_t flush_every = 1 + rep % 3;
    const int compression = rep % 2;
    // Kill mode: 0 = after a random delay, 1 = as the m-th flush begins,
    // 2 = as the m-th checkpoint begins.
    const int mode = rep % 4 == 1 ? 1 : rep % 4 == 3 ? 2 : 0;
    const int delay_ms = std::uniform_int_distribution<int>(0, 120)(rng);
    const int target = std::uniform_int_distribution<int>(1, 6)(rng);
    SCOPED_TRACE("rep " + std::to_string(rep) + " mode " + std::to_string(mode) + " delay " +
                 std::to_string(delay_ms) + " ms, target " + std::to_string(target) + ", flush_every " +
                 std::to_string(flush_every));

    int fds[2];
    ASSERT_EQ(::pipe(fds), 0);
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      ::close(fds[0]);
      crash_child(path, fds[1], flush_every, compression);
    }
    ::close(fds[1]);
    CrashReport report;
    const auto start = std::chrono::steady_clock::now();
    const auto deadline = start + std::chrono::milliseconds(mode == 0 ? delay_ms : 5000);
    int seen = 0;
    std::int64_t rec[2];
    while (next_record(fds[0], deadline, rec)) {
      absorb(rec, report);
      if ((mode == 1 && rec[0] == kFlushing) || (mode == 2 && rec[0] == kCheckpointing)) {
        if (++seen == target) break;
      }
    }
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the child ended by itself, status " << status;
    while (next_record(fds[0], std::chrono::steady_clock::now(), rec)) absorb(rec, report);
    ::close(fds[0]);
    killed_during_flush += mode == 1;
    killed_during_checkpoint += mode == 2;

    if (!std::filesystem::exists(path) || (report.flushed == 0 && report.checkpointed < 0)) {
      // Killed before anything was promised: an unreadable file is allowed,
      // but it must fail with our error, not crash.
      try {
        H5mdReader r(path);
      } catch (const H5mdError&) {
      }
      std::filesystem::remove(path);
      continue;
    }
    std::size_t kept = 0;
    {
      H5mdReader r(path);
      kept = r.num_frames();
      reported_total += report.flushed;
      readable_total += static_cast<std::int64_t>(kept);
      ASSERT_GE(r.num_frames(), static_cast<std::size_t>(report.flushed));
      // Every frame the reader offers must be complete and correct.
      for (std::size_t k = 0; k < r.num_frames(); ++k) {
        ASSERT_EQ(frame_difference(r.read_frame(k), make_frame(kCrashParticles, k)), "")
            << "frame " << k << " of " << r.num_frames();
      }
      const TimeSeries ke = r.kinetic_energy();
      ASSERT_GE(ke.value.size(), static_cast<std::size_t>(report.flushed));
      for (std::size_t k = 0; k < ke.value.size(); ++k) {
        ASSERT_EQ(ke.value[k], test::value(k, 0, 15)) << "kinetic energy sample " << k;
      }
      const TimeSeries crossings = r.drain_crossings().value();
      ASSERT_EQ(crossings.value.size(), ke.value.size());
      for (std::size_t k = 0; k < crossings.value.size(); ++k) {
        ASSERT_EQ(crossings.value[k], 7.0 * static_cast<double>(k)) << "drain-crossings sample " << k;
      }
      if (report.checkpointed >= 0) {
        ASSERT_TRUE(r.has_checkpoint());
        const Checkpoint cp = r.read_checkpoint();
        // The latest complete checkpoint: the last reported one, or the one
        // being written if it completed before the kill.
        EXPECT_TRUE(cp.frame.step == report.checkpointed || cp.frame.step == report.checkpoint_begun)
            << "checkpoint step " << cp.frame.step;
        const Checkpoint expected = make_checkpoint(kCrashParticles, cp.frame.step);
        EXPECT_EQ(frame_difference(cp.frame, expected.frame), "");
        EXPECT_TRUE(test::bitwise_equal(cp.history.sy, expected.history.sy));
        EXPECT_EQ(cp.engine_state, expected.engine_state);
        ++checkpoints_checked;
      }
    }
    // A restart continues the crashed file, and keeps every frame before it.
    {
      H5mdWriter w = H5mdWriter::open_append(path);
      EXPECT_EQ(w.num_frames(), kept);
      for (std::size_t k = kept; k < kept + 3; ++k) {
        w.append(make_frame(kCrashParticles, static_cast<std::int64_t>(k)));
      }
    }
    H5mdReader again(path);
    ASSERT_EQ(again.num_frames(), kept + 3);
    for (std::size_t k = 0; k < again.num_frames(); ++k) {
      ASSERT_EQ(
          frame_difference(again.read_frame(k), make_frame(kCrashParticles, static_cast<std::int64_t>(k))),
          "")
          << "frame " << k << " after the restart";
    }
    std::filesystem::remove(path);
  }
  std::printf(
      "%d kills: %lld frames reported flushed, %lld readable and correct, "
      "%lld checkpoints verified\n",
      kRepeats, static_cast<long long>(reported_total), static_cast<long long>(readable_total),
      static_cast<long long>(checkpoints_checked));
  EXPECT_GE(killed_during_flush, 5);
  EXPECT_GE(killed_during_checkpoint, 5);
}

}  // namespace
}  // namespace powderflow::io
