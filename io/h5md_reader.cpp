#include "io/h5md_reader.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "io/hdf5_util.h"

namespace powderflow::io {

namespace h5 = hdf5;
namespace lay = hdf5::layout;
using h5::check;
using h5::Handle;

namespace {

constexpr int kNumSeries = 3;
// Metadata reads retried in SWMR mode before a checksum failure is an error.
constexpr unsigned kSwmrReadAttempts = 16;
constexpr const char* kSeriesPaths[kNumSeries] = {lay::kPosition, lay::kVelocity, lay::kAngularVelocity};

bool has_hdf5_signature(const std::string& path) {
  // H5Fis_hdf5 also finds a signature at offsets 512, 1024, ... (user block).
  return H5Fis_hdf5(path.c_str()) > 0;
}

template <typename T>
void read_interleaved(hid_t ds, std::size_t frame, std::size_t n, hid_t mem_type, std::vector<double>& a,
                      std::vector<double>& b, std::vector<double>& c) {
  std::vector<T> buf(3 * n);
  h5::read_rows(ds, frame, 1, mem_type, buf.data());
  for (std::size_t i = 0; i < n; ++i) {
    a[i] = buf[3 * i];
    b[i] = buf[3 * i + 1];
    c[i] = buf[3 * i + 2];
  }
}

// Reads a [count][3] slab of a value dataset into three SoA arrays.
void read_series(hid_t ds, std::size_t frame, std::size_t n, Precision precision, std::vector<double>& a,
                 std::vector<double>& b, std::vector<double>& c) {
  a.resize(n);
  b.resize(n);
  c.resize(n);
  if (precision == Precision::kFloat32)
    read_interleaved<float>(ds, frame, n, H5T_NATIVE_FLOAT, a, b, c);
  else
    read_interleaved<double>(ds, frame, n, H5T_NATIVE_DOUBLE, a, b, c);
}

}  // namespace

struct H5mdReader::Impl {
  std::string path;
  Handle file;
  Handle series_value[kNumSeries];
  bool has_angular_velocity = false;
  Precision precision = Precision::kFloat64;
  int compression = 0;
  std::size_t n_frames = 0, n_particles = 0, n_ke = 0;
  std::vector<std::int64_t> steps, ids;
  std::vector<double> times, radii, masses;
  std::vector<std::int32_t> species;
  std::vector<std::string> species_names;
  Box box;
  SceneRecord scene;
  std::string format_version, creator_version;

  void open();
  void read_species(hid_t particles);
};

void H5mdReader::Impl::open() {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw std::runtime_error("no such file");
  if (std::filesystem::is_directory(path, ec)) throw std::runtime_error("is a directory");
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) throw std::runtime_error("cannot open the file for reading");
  }
  if (!has_hdf5_signature(path)) throw std::runtime_error("not an HDF5 file");
  // SWMR read sees a consistent file even while (or after) a writer runs or
  // crashed; files not written in SWMR mode need a plain open.
  // A metadata block failing its checksum is re-read, in SWMR mode, up to 100
  // times with a sleep that doubles each time (HDF5 1.10 H5C__load_entry): a
  // damaged file would block for hours (found by bench/fuzz). kSwmrReadAttempts
  // still outwaits a live writer's metadata write by far (~2^k us in total).
  Handle fapl(check(H5Pcreate(H5P_FILE_ACCESS), "H5Pcreate"), H5Pclose);
  check(H5Pset_metadata_read_attempts(fapl.get(), kSwmrReadAttempts), "H5Pset_metadata_read_attempts");
  hid_t id = H5Fopen(path.c_str(), H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, fapl.get());
  if (id < 0) id = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  file = Handle(check(id, "cannot open the HDF5 file (damaged or truncated?)"), H5Fclose);
  const hid_t f = file.get();

  // The stored end-of-allocation beyond the file's size means lost bytes.
  haddr_t eoa = 0;
  const auto size = std::filesystem::file_size(path);
  if (H5Fget_eoa(f, &eoa) >= 0 && eoa > size) {
    throw std::runtime_error("file is truncated: " + std::to_string(size) +
                             " bytes on disk, its HDF5 metadata expects " + std::to_string(eoa));
  }
  if (H5Lexists(f, "/h5md", H5P_DEFAULT) <= 0) {
    throw std::runtime_error("HDF5 file but not an H5MD trajectory (no /h5md group)");
  }
  if (!h5::has_attribute(f, lay::kFormatVersion)) {
    throw std::runtime_error("H5MD file not written by powderflow (no " + std::string(lay::kFormatVersion) +
                             " attribute)");
  }
  const auto version = h5::read_int_attribute(f, lay::kFormatVersion);
  if (version.size() != 2) throw std::runtime_error("malformed powderflow_format_version");
  format_version = std::to_string(version[0]) + "." + std::to_string(version[1]);
  if (version[0] > kTrajectoryFormatMajor) {
    throw std::runtime_error("written in powderflow trajectory format " + format_version +
                             ", newer than this build reads (" + std::to_string(kTrajectoryFormatMajor) +
                             ".x); upgrade powderflow");
  }
  {
    Handle creator = h5::open_group(f, "/h5md/creator");
    creator_version = h5::read_string_attribute(creator.get(), "version").at(0);
  }

  has_angular_velocity = h5::exists(f, lay::kAngularVelocity);
  for (int i = 0; i < (has_angular_velocity ? 3 : 2); ++i) {
    series_value[i] = h5::open_dataset(f, std::string(kSeriesPaths[i]) + "/value");
  }
  Handle step_ds = h5::open_dataset(f, std::string(lay::kPosition) + "/step");
  Handle time_ds = h5::open_dataset(f, std::string(lay::kPosition) + "/time");
  Handle pf = h5::open_group(f, lay::kPowderflow);
  // Frames are complete once flushed: trust the published count, capped by
  // every extent (a crash may leave some arrays one frame longer than others).
  std::size_t n = static_cast<std::size_t>(
      std::max<std::int64_t>(0, h5::read_int_attribute(pf.get(), lay::kFlushedFrames).at(0)));
  for (const Handle* d : {&series_value[0], &series_value[1], &series_value[2], &step_ds, &time_ds}) {
    if (d->valid()) n = std::min<std::size_t>(n, h5::extent(d->get()).at(0));
  }
  n_frames = n;
  n_ke = static_cast<std::size_t>(
      std::max<std::int64_t>(0, h5::read_int_attribute(pf.get(), lay::kFlushedSamples).at(0)));
  steps = h5::read_vector<std::int64_t>(step_ds.get(), 0, n_frames);
  times = h5::read_vector<double>(time_ds.get(), 0, n_frames);

  const auto dims = h5::extent(series_value[0].get());
  if (dims.size() != 3 || dims[2] != 3) throw std::runtime_error("position value is not [T][N][3]");
  n_particles = static_cast<std::size_t>(dims[1]);
  {
    Handle type(check(H5Dget_type(series_value[0].get()), "value type"), H5Tclose);
    precision = H5Tget_size(type.get()) == 4 ? Precision::kFloat32 : Precision::kFloat64;
    Handle dcpl(check(H5Dget_create_plist(series_value[0].get()), "value properties"), H5Pclose);
    for (int i = 0; i < H5Pget_nfilters(dcpl.get()); ++i) {
      unsigned flags = 0, cd[8] = {};
      std::size_t ncd = 8;
      if (H5Pget_filter2(dcpl.get(), static_cast<unsigned>(i), &flags, &ncd, cd, 0, nullptr, nullptr) ==
              H5Z_FILTER_DEFLATE &&
          ncd > 0) {
        compression = static_cast<int>(cd[0]);
      }
    }
  }

  Handle particles = h5::open_group(f, lay::kParticles);
  auto read_static = [&](const char* name, auto tag) {
    Handle ds = h5::open_dataset(particles.get(), name);
    if (h5::extent(ds.get()).at(0) != n_particles) {
      throw std::runtime_error(std::string("particles/all/") + name + " length differs from N");
    }
    return h5::read_vector<decltype(tag)>(ds.get(), 0, n_particles);
  };
  ids = read_static("id", std::int64_t{});
  radii = read_static("radius", double{});
  masses = read_static("mass", double{});
  read_species(particles.get());

  box = h5::read_box(f);

  Handle params = h5::open_group(f, lay::kParameters);
  auto text = [&](const char* name) {
    const auto v = h5::read_string_dataset(params.get(), name);
    return v.empty() ? std::string() : v[0];
  };
  scene.source = text("scene_source");
  scene.text = text("scene_text");
  scene.overrides = h5::read_string_dataset(params.get(), "scene_overrides");
  scene.resolved = text("resolved_scene");
}

void H5mdReader::Impl::read_species(hid_t particles) {
  Handle ds = h5::open_dataset(particles, "species");
  if (h5::extent(ds.get()).at(0) != n_particles) {
    throw std::runtime_error("particles/all/species length differs from N");
  }
  species = h5::read_vector<std::int32_t>(ds.get(), 0, n_particles);
  species_names = h5::read_string_attribute(ds.get(), "names");
  for (std::int32_t code : species) {
    if (code < 0 || static_cast<std::size_t>(code) >= species_names.size()) {
      throw std::runtime_error("species code " + std::to_string(code) + " has no name");
    }
  }
}
H5mdReader::H5mdReader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  h5::silence_errors();
  impl_->path = path;
  guarded(path, [&] { impl_->open(); });
}

H5mdReader::H5mdReader(H5mdReader&&) noexcept = default;
H5mdReader& H5mdReader::operator=(H5mdReader&&) noexcept = default;
H5mdReader::~H5mdReader() = default;

const std::string& H5mdReader::path() const { return impl_->path; }
std::size_t H5mdReader::num_frames() const { return impl_->n_frames; }
std::size_t H5mdReader::num_particles() const { return impl_->n_particles; }
const std::vector<std::int64_t>& H5mdReader::steps() const { return impl_->steps; }
const std::vector<double>& H5mdReader::times() const { return impl_->times; }
const std::vector<std::string>& H5mdReader::species_names() const { return impl_->species_names; }
const std::vector<std::int64_t>& H5mdReader::ids() const { return impl_->ids; }
const std::vector<std::int32_t>& H5mdReader::species() const { return impl_->species; }
const std::vector<double>& H5mdReader::radii() const { return impl_->radii; }
const std::vector<double>& H5mdReader::masses() const { return impl_->masses; }
const Box& H5mdReader::box() const { return impl_->box; }
bool H5mdReader::has_angular_velocity() const { return impl_->has_angular_velocity; }
Precision H5mdReader::precision() const { return impl_->precision; }
int H5mdReader::compression() const { return impl_->compression; }
const SceneRecord& H5mdReader::scene() const { return impl_->scene; }
std::string H5mdReader::format_version() const { return impl_->format_version; }
std::string H5mdReader::creator_version() const { return impl_->creator_version; }

Frame H5mdReader::read_frame(std::size_t k) const {
  const Impl& m = *impl_;
  return guarded(m.path, [&] {
    if (k >= m.n_frames) {
      throw std::runtime_error("frame " + std::to_string(k) + " requested, the file has " +
                               std::to_string(m.n_frames));
    }
    Frame frame;
    frame.step = m.steps[k];
    frame.time = m.times[k];
    frame.box = m.box;
    frame.species_names = m.species_names;
    frame.has_angular_velocity = m.has_angular_velocity;
    ParticleArrays& p = frame.particles;
    p.resize(m.n_particles);
    p.id = m.ids;
    p.species = m.species;
    p.radius = m.radii;
    p.mass = m.masses;
    const std::size_t n = m.n_particles;
    read_series(m.series_value[0].get(), k, n, m.precision, p.x, p.y, p.z);
    read_series(m.series_value[1].get(), k, n, m.precision, p.vx, p.vy, p.vz);
    if (m.has_angular_velocity) {
      read_series(m.series_value[2].get(), k, n, m.precision, p.wx, p.wy, p.wz);
    }
    return frame;
  });
}

std::vector<Frame> H5mdReader::read_frames(std::size_t first, std::size_t count) const {
  if (first + count > impl_->n_frames) {
    throw H5mdError(impl_->path, "frames " + std::to_string(first) + ".." + std::to_string(first + count) +
                                     " requested, the file has " + std::to_string(impl_->n_frames));
  }
  std::vector<Frame> frames;
  frames.reserve(count);
  for (std::size_t k = first; k < first + count; ++k) frames.push_back(read_frame(k));
  return frames;
}

namespace {

// The first `samples` of the time series in `group` (fewer if a dataset is
// shorter), its values read as `Value`.
template <class Value>
TimeSeries read_time_series(hid_t file, const char* group, std::size_t samples) {
  Handle g = h5::open_group(file, group);
  Handle step = h5::open_dataset(g.get(), "step");
  Handle time = h5::open_dataset(g.get(), "time");
  Handle value = h5::open_dataset(g.get(), "value");
  std::size_t n = samples;
  for (const Handle* d : {&step, &time, &value}) {
    n = std::min<std::size_t>(n, h5::extent(d->get()).at(0));
  }
  TimeSeries s;
  s.step = h5::read_vector<std::int64_t>(step.get(), 0, n);
  s.time = h5::read_vector<double>(time.get(), 0, n);
  const auto v = h5::read_vector<Value>(value.get(), 0, n);
  s.value.assign(v.begin(), v.end());
  return s;
}

}  // namespace

TimeSeries H5mdReader::kinetic_energy() const {
  const Impl& m = *impl_;
  return guarded(m.path, [&] { return read_time_series<double>(m.file.get(), lay::kKineticEnergy, m.n_ke); });
}

std::optional<TimeSeries> H5mdReader::drain_crossings() const {
  const Impl& m = *impl_;
  return guarded(m.path, [&]() -> std::optional<TimeSeries> {
    if (!h5::exists(m.file.get(), lay::kDrainCrossings)) return std::nullopt;
    return read_time_series<std::int64_t>(m.file.get(), lay::kDrainCrossings, m.n_ke);
  });
}

std::optional<double> H5mdReader::steady_state_time() const {
  const Impl& m = *impl_;
  return guarded(m.path, [&]() -> std::optional<double> {
    Handle g = h5::open_group(m.file.get(), lay::kKineticEnergy);
    if (!h5::has_attribute(g.get(), lay::kSteadyStateTime)) return std::nullopt;
    const double t = h5::read_double_attribute(g.get(), lay::kSteadyStateTime).at(0);
    if (std::isnan(t)) return std::nullopt;
    return t;
  });
}

bool H5mdReader::has_checkpoint() const {
  const Impl& m = *impl_;
  return guarded(m.path, [&] {
    Handle g = h5::open_group(m.file.get(), lay::kCheckpoint);
    const auto latest = h5::read_int_attribute(g.get(), lay::kLatestSlot).at(0);
    return latest >= 0 && latest < lay::kCheckpointSlots;
  });
}

Checkpoint H5mdReader::read_checkpoint() const {
  const Impl& m = *impl_;
  return guarded(m.path, [&] {
    if (!has_checkpoint()) throw std::runtime_error("the trajectory holds no checkpoint");
    Handle c = h5::open_group(m.file.get(), lay::kCheckpoint);
    const auto slot = h5::read_int_attribute(c.get(), lay::kLatestSlot).at(0);
    Handle g = h5::open_group(c.get(), "slot_" + std::to_string(slot));
    const hid_t s = g.get();
    auto count = [&](const char* name) {
      return static_cast<std::size_t>(h5::read_int_attribute(s, name).at(0));
    };
    const std::size_t n = count("n_particles"), nc = count("n_contacts");
    const std::size_t nb = count("n_engine_bytes");
    auto array = [&](const char* name, std::size_t rows, auto tag) {
      Handle ds = h5::open_dataset(s, name);
      return h5::read_vector<decltype(tag)>(ds.get(), 0, rows);
    };
    Checkpoint cp;
    Frame& f = cp.frame;
    f.step = h5::read_int_attribute(s, "step").at(0);
    f.time = h5::read_double_attribute(s, "time").at(0);
    f.has_angular_velocity = h5::read_int_attribute(s, "has_angular_velocity").at(0) != 0;
    f.species_names = m.species_names;
    const auto lo = h5::read_double_attribute(s, "box_lo");
    const auto hi = h5::read_double_attribute(s, "box_hi");
    const auto periodic = h5::read_int_attribute(s, "box_periodic");
    for (int a = 0; a < 3; ++a) {
      f.box.lo[a] = lo.at(a);
      f.box.hi[a] = hi.at(a);
      f.box.periodic[a] = periodic.at(a) != 0;
    }
    ParticleArrays& p = f.particles;
    p.resize(n);
    p.id = array("id", n, std::int64_t{});
    p.species = array("species", n, std::int32_t{});
    const auto doubles = lay::particle_doubles(p);
    for (std::size_t i = 0; i < doubles.size(); ++i) {
      *doubles[i] = array(lay::kParticleDoubles[i], n, double{});
    }
    ContactHistory& h = cp.history;
    h.id_i = array("id_i", nc, std::int64_t{});
    h.id_j = array("id_j", nc, std::int64_t{});
    const auto history = lay::history_doubles(h);
    for (std::size_t i = 0; i < history.size(); ++i) {
      *history[i] = array(lay::kHistoryDoubles[i], nc, double{});
    }
    const auto bytes = array("engine_state", nb, std::uint8_t{});
    cp.engine_state.assign(bytes.begin(), bytes.end());
    return cp;
  });
}

}  // namespace powderflow::io
