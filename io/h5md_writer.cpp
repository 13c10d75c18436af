#include "io/h5md_writer.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <limits>

#include "io/hdf5_util.h"

#ifndef POWDERFLOW_VERSION
#define POWDERFLOW_VERSION "unknown"
#endif

namespace powderflow::io {

namespace h5 = hdf5;
namespace lay = hdf5::layout;
using h5::check;
using h5::Handle;

H5mdError::H5mdError(const std::string& path, const std::string& what)
    : std::runtime_error(path + ": " + what), path_(path) {}

H5mdWriterOptions H5mdWriterOptions::from_scene(const Scene& scene) {
  H5mdWriterOptions o;
  o.precision = scene.precision;
  o.compression = scene.compression;
  o.flush_every = scene.flush_every;
  return o;
}

SceneRecord SceneRecord::from_scene(const Scene& scene) {
  return SceneRecord{scene.source, scene.text, scene.overrides, to_ini(scene)};
}

namespace {

// The three per-particle vector time series, in file order.
constexpr int kNumSeries = 3;
constexpr const char* kSeriesPaths[kNumSeries] = {lay::kPosition, lay::kVelocity, lay::kAngularVelocity};
constexpr const char* kSeriesUnits[kNumSeries] = {"d_p", "d_p/tau", "1/tau"};

std::string author_name(const H5mdWriterOptions& o) {
  if (!o.author.empty()) return o.author;
  for (const char* var : {"USER", "LOGNAME"}) {
    if (const char* v = std::getenv(var); v != nullptr && v[0] != '\0') return v;
  }
  return "unknown";
}

// Space allocated ahead of HDF5's writes (Impl::reserve_space).
constexpr std::size_t kMinReserveBytes = 1 << 20;
constexpr hsize_t kPageBytes = 4096;
constexpr std::size_t kReserveBytesPerParticle = 200;

// Cuts the space reserve_space allocated beyond HDF5's end of allocation.
void trim_reserved_tail(const std::string& path) {
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return;
  haddr_t eoa = 0;
  const bool have_eoa = H5Fget_eoa(f, &eoa) >= 0;
  H5Fclose(f);
  std::error_code ec;
  if (have_eoa && eoa > 0 && std::filesystem::file_size(path, ec) > eoa && !ec) {
    std::filesystem::resize_file(path, eoa, ec);
  }
}

Handle file_access(bool clear_crash_flags) {
  Handle fapl(check(H5Pcreate(H5P_FILE_ACCESS), "file access list"), H5Pclose);
  // SWMR needs the 1.10 file format.
  check(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_LATEST, H5F_LIBVER_LATEST), "libver bounds");
  if (clear_crash_flags) {
    // A killed SWMR writer leaves "open for writing" flags in the superblock
    // that refuse a new writer; this is the property h5clear -s sets.
    hbool_t clear = 1;
    H5Pset(fapl.get(), "clear_status_flags", &clear);
  }
  return fapl;
}

}  // namespace

struct H5mdWriter::Impl {
  std::string path;
  H5mdWriterOptions options;
  Handle file;
  Handle powderflow_group, ke_group, checkpoint_group;
  Handle series_value[kNumSeries], frame_step, frame_time;
  Handle ke_step, ke_time, ke_value;
  Handle drain_value;  // invalid in a 1.0 file being appended to
  Handle slot_group[lay::kCheckpointSlots];

  std::size_t n_particles = 0;
  std::vector<std::int64_t> ids;
  Box box;
  bool has_angular_velocity = true;
  std::size_t n_frames = 0, n_ke = 0;
  std::int64_t last_step = -1, last_ke_step = std::numeric_limits<std::int64_t>::min();
  std::int64_t latest_slot = -1;
  std::vector<double> buffer64;
  std::vector<float> buffer32;

  int num_series() const { return has_angular_velocity ? 3 : 2; }

  void create(const SceneRecord& scene, const Frame& s);
  void reopen();
  void open_handles();
  void write_series(int series, const std::vector<double>& a, const std::vector<double>& b,
                    const std::vector<double>& c);
  void flush_file();
  void flush();
  void close();
  void reserve_space();
  void require_open() const {
    if (!file.valid()) throw std::runtime_error("the trajectory is closed");
  }
};

void H5mdWriter::Impl::create(const SceneRecord& scene, const Frame& s) {
  const ParticleArrays& p = s.particles;
  n_particles = p.size();
  ids = p.id;
  box = s.box;
  has_angular_velocity = s.has_angular_velocity;
  if (s.species_names.empty()) throw std::runtime_error("the frame has no species names");
  for (std::int32_t code : p.species) {
    if (code < 0 || static_cast<std::size_t>(code) >= s.species_names.size()) {
      throw std::runtime_error("species code " + std::to_string(code) +
                               " has no name in the frame's species table");
    }
  }
  if (options.compression < 0 || options.compression > 9) {
    throw std::runtime_error("compression must be 0..9, got " + std::to_string(options.compression));
  }

  // EXCL makes the refusal atomic: an existing file is never touched.
  const unsigned mode = options.overwrite ? H5F_ACC_TRUNC : H5F_ACC_EXCL;
  if (!options.overwrite && std::filesystem::exists(path)) {
    throw std::runtime_error("file exists; refusing to overwrite it (use --force to replace it)");
  }
  Handle fapl = file_access(false);
  // A SIGKILL can cut a write() between two memory pages, never inside one.
  // HDF5 rewrites object headers in place at every flush, so a header that
  // straddles a page boundary can be left half old, half new, and with it the
  // whole file unreadable (found by H5mdCrash in ~1 of 5000 kills). Paged
  // aggregation keeps every small metadata block inside one 4 KiB page.
  Handle fcpl(check(H5Pcreate(H5P_FILE_CREATE), "file creation list"), H5Pclose);
  check(H5Pset_file_space_strategy(fcpl.get(), H5F_FSPACE_STRATEGY_PAGE, 0, 1), "file space strategy");
  check(H5Pset_file_space_page_size(fcpl.get(), kPageBytes), "file space page size");
  file = Handle(check(H5Fcreate(path.c_str(), mode, fcpl.get(), fapl.get()), "cannot create file"), H5Fclose);
  const hid_t f = file.get();
  h5::write_attribute(f, lay::kFormatVersion,
                      std::vector<std::int32_t>{kTrajectoryFormatMajor, kTrajectoryFormatMinor});

  {
    Handle h5md = h5::create_group(f, "/h5md");
    h5::write_attribute(h5md.get(), "version", std::vector<std::int32_t>{1, 1});
    Handle author = h5::create_group(f, "/h5md/author");
    h5::write_attribute(author.get(), "name", author_name(options));
    Handle creator = h5::create_group(f, "/h5md/creator");
    h5::write_attribute(creator.get(), "name", std::string("powderflow"));
    h5::write_attribute(creator.get(), "version", std::string(POWDERFLOW_VERSION));
  }
  {
    Handle g = h5::create_group(f, lay::kBox);
    h5::write_attribute(g.get(), "dimension", std::int64_t{3});
    std::vector<std::string> boundary;
    for (bool periodic : box.periodic) boundary.emplace_back(periodic ? "periodic" : "none");
    h5::write_attribute(g.get(), "boundary", boundary);
    h5::write_vector(g.get(), "edges", std::vector<double>{box.length(0), box.length(1), box.length(2)},
                     H5T_IEEE_F64LE);
    h5::write_vector(g.get(), "lower_corner", std::vector<double>(box.lo.begin(), box.lo.end()),
                     H5T_IEEE_F64LE);
  }
  {
    Handle g = h5::open_group(f, lay::kParticles);
    h5::write_vector(g.get(), "id", p.id, H5T_STD_I64LE);
    // Integer codes (H5MD allows integers or an enumeration): XDMF readers
    // such as ParaView's cannot convert an HDF5 enumeration; the names go in
    // an attribute, index = code.
    h5::write_vector(g.get(), "species", p.species, H5T_STD_I32LE);
    Handle species_ds = h5::open_dataset(g.get(), "species");
    h5::write_attribute(species_ds.get(), "names", s.species_names);
    h5::write_vector(g.get(), "radius", p.radius, H5T_IEEE_F64LE);
    h5::write_vector(g.get(), "mass", p.mass, H5T_IEEE_F64LE);
  }
  const hid_t value_type = options.precision == Precision::kFloat32 ? H5T_IEEE_F32LE : H5T_IEEE_F64LE;
  for (int i = 0; i < num_series(); ++i) {
    Handle g = h5::create_group(f, kSeriesPaths[i]);
    Handle v = h5::create_extendable(g.get(), "value", value_type, {n_particles, 3}, 1, options.compression);
    h5::write_attribute(v.get(), "unit", std::string(kSeriesUnits[i]));
    if (i == 0) {
      h5::create_extendable(g.get(), "step", H5T_STD_I64LE, {}, 1024, 0);
      Handle t = h5::create_extendable(g.get(), "time", H5T_IEEE_F64LE, {}, 1024, 0);
      h5::write_attribute(t.get(), "unit", std::string("tau"));
    } else {
      // Sampled together with position: share its step and time (H5MD 1.1).
      for (const char* name : {"step", "time"}) {
        const std::string target = std::string(lay::kPosition) + "/" + name;
        check(H5Lcreate_hard(f, target.c_str(), g.get(), name, H5P_DEFAULT, H5P_DEFAULT),
              std::string("link ") + name);
      }
    }
  }
  {
    Handle g = h5::create_group(f, lay::kKineticEnergy);
    h5::create_extendable(g.get(), "step", H5T_STD_I64LE, {}, 1024, 0);
    Handle t = h5::create_extendable(g.get(), "time", H5T_IEEE_F64LE, {}, 1024, 0);
    h5::write_attribute(t.get(), "unit", std::string("tau"));
    Handle v = h5::create_extendable(g.get(), "value", H5T_IEEE_F64LE, {}, 1024, 0);
    h5::write_attribute(v.get(), "unit", std::string("m_p g d_p"));
    h5::write_attribute(g.get(), lay::kSteadyStateTime, std::numeric_limits<double>::quiet_NaN());
  }
  {
    Handle g = h5::create_group(f, lay::kDrainCrossings);
    for (const char* name : {"step", "time"}) {
      const std::string target = std::string(lay::kKineticEnergy) + "/" + name;
      check(H5Lcreate_hard(f, target.c_str(), g.get(), name, H5P_DEFAULT, H5P_DEFAULT),
            std::string("link ") + name);
    }
    Handle v = h5::create_extendable(g.get(), "value", H5T_STD_I64LE, {}, 1024, 0);
    h5::write_attribute(v.get(), "unit", std::string("particles"));
  }
  {
    Handle g = h5::create_group(f, lay::kParameters);
    h5::write_string_dataset(g.get(), "scene_source", scene.source);
    h5::write_string_dataset(g.get(), "scene_text", scene.text);
    h5::write_string_dataset(g.get(), "scene_overrides", scene.overrides);
    h5::write_string_dataset(g.get(), "resolved_scene", scene.resolved);
  }
  {
    Handle g = h5::create_group(f, lay::kPowderflow);
    h5::write_attribute(g.get(), lay::kFlushedFrames, std::int64_t{0});
    h5::write_attribute(g.get(), lay::kFlushedSamples, std::int64_t{0});
    Handle c = h5::create_group(f, lay::kCheckpoint);
    h5::write_attribute(c.get(), lay::kLatestSlot, std::int64_t{-1});
    // SWMR forbids creating objects later, so both slots are made now; their
    // arrays grow (never shrink) to the largest checkpoint written.
    const hsize_t particle_chunk = std::clamp<hsize_t>(n_particles, 1, 65536);
    for (int slot = 0; slot < lay::kCheckpointSlots; ++slot) {
      Handle sg = h5::create_group(c.get(), "slot_" + std::to_string(slot));
      const hid_t g2 = sg.get();
      h5::create_extendable(g2, "id", H5T_STD_I64LE, {}, particle_chunk, 0);
      h5::create_extendable(g2, "species", H5T_STD_I32LE, {}, particle_chunk, 0);
      for (const char* name : lay::kParticleDoubles) {
        h5::create_extendable(g2, name, H5T_IEEE_F64LE, {}, particle_chunk, 0);
      }
      h5::create_extendable(g2, "id_i", H5T_STD_I64LE, {}, 16384, 0);
      h5::create_extendable(g2, "id_j", H5T_STD_I64LE, {}, 16384, 0);
      for (const char* name : lay::kHistoryDoubles) {
        h5::create_extendable(g2, name, H5T_IEEE_F64LE, {}, 16384, 0);
      }
      h5::create_extendable(g2, "engine_state", H5T_STD_U8LE, {}, 16384, 0);
      for (const char* name :
           {"step", "n_particles", "n_contacts", "n_engine_bytes", "has_angular_velocity"}) {
        h5::write_attribute(g2, name, std::int64_t{0});
      }
      h5::write_attribute(g2, "time", 0.0);
      h5::write_attribute(g2, "box_lo", std::vector<double>(3, 0.0));
      h5::write_attribute(g2, "box_hi", std::vector<double>(3, 0.0));
      h5::write_attribute(g2, "box_periodic", std::vector<std::int32_t>(3, 0));
    }
  }
  check(H5Fflush(f, H5F_SCOPE_GLOBAL), "flush");
  open_handles();
  check(H5Fstart_swmr_write(f), "cannot start SWMR writing");
}

void H5mdWriter::Impl::reopen() {
  if (!std::filesystem::exists(path)) throw std::runtime_error("no such file");
  Handle fapl = file_access(true);
  file = Handle(check(H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl.get()),
                      "cannot open for appending (not an HDF5 file, or not written by "
                      "powderflow)"),
                H5Fclose);
  const hid_t f = file.get();
  // A writer killed mid-flush can leave chunks indexed past the end of
  // allocation its superblock records (the index reached the disk, the
  // superblock did not); trimming them then fails with "addr overflow", and
  // new space would be handed out over them. They all lie in the space
  // reserve_space fallocated, so the file's size bounds them: EOA := max(EOA, EOF).
  check(H5Fincrement_filesize(f, 0), "end of allocation");
  if (!h5::has_attribute(f, lay::kFormatVersion)) {
    throw std::runtime_error("not a powderflow trajectory (no " + std::string(lay::kFormatVersion) +
                             " attribute)");
  }
  const auto version = h5::read_int_attribute(f, lay::kFormatVersion);
  if (version.empty() || version[0] != kTrajectoryFormatMajor) {
    throw std::runtime_error("trajectory format " +
                             (version.empty() ? std::string("?") : std::to_string(version[0])) +
                             ".x cannot be appended to by this powderflow (format " +
                             std::to_string(kTrajectoryFormatMajor) + ".x)");
  }
  has_angular_velocity = h5::exists(f, lay::kAngularVelocity);
  open_handles();

  n_frames =
      static_cast<std::size_t>(h5::read_int_attribute(powderflow_group.get(), lay::kFlushedFrames).at(0));
  n_ke = static_cast<std::size_t>(h5::read_int_attribute(powderflow_group.get(), lay::kFlushedSamples).at(0));
  // Drop whatever a crash left past the last flush.
  for (int i = 0; i < num_series(); ++i) h5::set_rows(series_value[i].get(), n_frames);
  h5::set_rows(frame_step.get(), n_frames);
  h5::set_rows(frame_time.get(), n_frames);
  for (const Handle* d : {&ke_step, &ke_time, &ke_value}) h5::set_rows(d->get(), n_ke);
  if (drain_value.valid()) h5::set_rows(drain_value.get(), n_ke);

  const auto value_dims = h5::extent(series_value[0].get());
  n_particles = static_cast<std::size_t>(value_dims.at(1));
  {
    Handle value_type(check(H5Dget_type(series_value[0].get()), "value type"), H5Tclose);
    options.precision = H5Tget_size(value_type.get()) == 4 ? Precision::kFloat32 : Precision::kFloat64;
  }
  Handle id_ds = h5::open_dataset(f, std::string(lay::kParticles) + "/id");
  ids = h5::read_vector<std::int64_t>(id_ds.get(), 0, n_particles);
  box = h5::read_box(f);
  if (n_frames > 0) last_step = h5::read_vector<std::int64_t>(frame_step.get(), n_frames - 1, 1)[0];
  if (n_ke > 0) last_ke_step = h5::read_vector<std::int64_t>(ke_step.get(), n_ke - 1, 1)[0];
  latest_slot = h5::read_int_attribute(checkpoint_group.get(), lay::kLatestSlot).at(0);
  check(H5Fflush(f, H5F_SCOPE_GLOBAL), "flush");
  check(H5Fstart_swmr_write(f), "cannot start SWMR writing");
}

void H5mdWriter::Impl::open_handles() {
  const hid_t f = file.get();
  powderflow_group = h5::open_group(f, lay::kPowderflow);
  ke_group = h5::open_group(f, lay::kKineticEnergy);
  checkpoint_group = h5::open_group(f, lay::kCheckpoint);
  for (int i = 0; i < num_series(); ++i) {
    series_value[i] = h5::open_dataset(f, std::string(kSeriesPaths[i]) + "/value");
  }
  frame_step = h5::open_dataset(f, std::string(lay::kPosition) + "/step");
  frame_time = h5::open_dataset(f, std::string(lay::kPosition) + "/time");
  ke_step = h5::open_dataset(ke_group.get(), "step");
  ke_time = h5::open_dataset(ke_group.get(), "time");
  ke_value = h5::open_dataset(ke_group.get(), "value");
  // SWMR cannot add it to a 1.0 file: such a file goes on without the series.
  if (h5::exists(f, lay::kDrainCrossings)) {
    drain_value = h5::open_dataset(f, std::string(lay::kDrainCrossings) + "/value");
  }
  for (int slot = 0; slot < lay::kCheckpointSlots; ++slot) {
    slot_group[slot] = h5::open_group(checkpoint_group.get(), "slot_" + std::to_string(slot));
  }
}

void H5mdWriter::Impl::write_series(int series, const std::vector<double>& a, const std::vector<double>& b,
                                    const std::vector<double>& c) {
  const hid_t ds = series_value[series].get();
  h5::set_rows(ds, n_frames + 1);
  const std::size_t n = n_particles;
  if (options.precision == Precision::kFloat32) {
    buffer32.resize(3 * n);
    for (std::size_t i = 0; i < n; ++i) {
      buffer32[3 * i] = static_cast<float>(a[i]);
      buffer32[3 * i + 1] = static_cast<float>(b[i]);
      buffer32[3 * i + 2] = static_cast<float>(c[i]);
    }
    h5::write_rows(ds, n_frames, 1, H5T_NATIVE_FLOAT, buffer32.data());
  } else {
    buffer64.resize(3 * n);
    for (std::size_t i = 0; i < n; ++i) {
      buffer64[3 * i] = a[i];
      buffer64[3 * i + 1] = b[i];
      buffer64[3 * i + 2] = c[i];
    }
    h5::write_rows(ds, n_frames, 1, H5T_NATIVE_DOUBLE, buffer64.data());
  }
}

// Disk full: HDF5 1.10 neither survives nor undoes a failed write (the
// superblock then claims bytes that never reached the disk, so the file no
// longer opens, and its exit handler crashes on the half-closed file). So the
// space for the next frame or checkpoint and its metadata is allocated before
// HDF5 writes anything: if posix_fallocate fails, nothing has been written
// and the file still closes cleanly with every frame so far. The zeros beyond
// the end of allocation are cut off by close().
void H5mdWriter::Impl::reserve_space() {
  haddr_t eoa = 0;
  check(H5Fget_eoa(file.get(), &eoa), "end of allocation");
  void* handle = nullptr;
  check(H5Fget_vfd_handle(file.get(), H5P_DEFAULT, &handle), "file descriptor");
  // A frame is <= 72 bytes per particle, a checkpoint ~ 150 with its contacts;
  // four times that plus room for the metadata of step/time/energy chunks.
  const auto reserve = static_cast<off_t>(kMinReserveBytes + 4 * kReserveBytesPerParticle * n_particles);
  const int err = ::posix_fallocate(*static_cast<int*>(handle), static_cast<off_t>(eoa), reserve);
  if (err != 0) {
    throw std::runtime_error("disk full: cannot allocate " + std::to_string(reserve) +
                             " bytes for the next frame (" + std::strerror(err) + "); the file keeps the " +
                             std::to_string(n_frames) + " frames written so far");
  }
}

void H5mdWriter::Impl::flush_file() {
  check(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), "flush");
  if (options.fsync) {
    void* handle = nullptr;
    check(H5Fget_vfd_handle(file.get(), H5P_DEFAULT, &handle), "file descriptor");
    if (::fsync(*static_cast<int*>(handle)) != 0) throw std::runtime_error("fsync failed");
  }
}

void H5mdWriter::Impl::flush() {
  require_open();
  // First make the data durable, then publish the counts that the reader
  // trusts: a crash between the two leaves the previous, valid counts.
  flush_file();
  h5::write_attribute(powderflow_group.get(), lay::kFlushedFrames, static_cast<std::int64_t>(n_frames));
  h5::write_attribute(powderflow_group.get(), lay::kFlushedSamples, static_cast<std::int64_t>(n_ke));
  flush_file();
}

void H5mdWriter::Impl::close() {
  if (!file.valid()) return;
  // Every object is closed even when the last flush fails (disk full): a file
  // left open is flushed again by HDF5's exit handler, which then crashes
  // (SIGSEGV in H5F__close_cb; found by tests/reliability/disk_full_test).
  std::exception_ptr flush_failure;
  try {
    flush();
  } catch (...) {
    flush_failure = std::current_exception();
  }
  for (auto* h : {&powderflow_group, &ke_group, &checkpoint_group, &frame_step, &frame_time, &ke_step,
                  &ke_time, &ke_value, &drain_value}) {
    h->reset();
  }
  for (auto& h : series_value) h.reset();
  for (auto& h : slot_group) h.reset();
  const herr_t closed = H5Fclose(file.release());
  if (flush_failure) std::rethrow_exception(flush_failure);
  check(closed, "close");
  trim_reserved_tail(path);
}

H5mdWriter::H5mdWriter(const std::string& path, const SceneRecord& scene, const Frame& static_data,
                       const H5mdWriterOptions& options)
    : impl_(std::make_unique<Impl>()) {
  h5::silence_errors();
  impl_->path = path;
  impl_->options = options;
  guarded(path, [&] {
    try {
      impl_->create(scene, static_data);
    } catch (...) {
      // Do not leave a half-made file behind (unless it was someone else's).
      const bool made_here = impl_->file.valid();
      impl_ = std::make_unique<Impl>();
      if (made_here) std::filesystem::remove(path);
      throw;
    }
  });
}

H5mdWriter::H5mdWriter(const std::string& path, const Scene& scene, const Frame& static_data,
                       const H5mdWriterOptions& options)
    : H5mdWriter(path, SceneRecord::from_scene(scene), static_data, options) {}

H5mdWriter::H5mdWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

H5mdWriter H5mdWriter::open_append(const std::string& path, const H5mdWriterOptions& options) {
  h5::silence_errors();
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->options = options;
  guarded(path, [&] { impl->reopen(); });
  return H5mdWriter(std::move(impl));
}

H5mdWriter::H5mdWriter(H5mdWriter&&) noexcept = default;
H5mdWriter& H5mdWriter::operator=(H5mdWriter&&) noexcept = default;

H5mdWriter::~H5mdWriter() {
  if (!impl_) return;
  try {
    impl_->close();
  } catch (...) {
    // Destructors must not throw; close() reports the error to callers who ask.
  }
}

void H5mdWriter::append(const Frame& frame) {
  Impl& m = *impl_;
  guarded(m.path, [&] {
    m.require_open();
    m.reserve_space();
    const ParticleArrays& p = frame.particles;
    if (p.size() != m.n_particles) {
      throw std::runtime_error("frame at step " + std::to_string(frame.step) + " has " +
                               std::to_string(p.size()) + " particles, the trajectory " +
                               std::to_string(m.n_particles));
    }
    if (p.id != m.ids) {
      throw std::runtime_error("frame at step " + std::to_string(frame.step) +
                               " lists particle ids in a different order than the trajectory");
    }
    if (frame.box.lo != m.box.lo || frame.box.hi != m.box.hi || frame.box.periodic != m.box.periodic) {
      throw std::runtime_error("frame at step " + std::to_string(frame.step) +
                               " has a different box (the box is time-independent here)");
    }
    if (frame.has_angular_velocity != m.has_angular_velocity) {
      throw std::runtime_error("frame at step " + std::to_string(frame.step) +
                               (m.has_angular_velocity ? " lacks" : " has") +
                               " angular velocity, unlike the trajectory");
    }
    if (frame.step <= m.last_step) {
      throw std::runtime_error("frame step " + std::to_string(frame.step) +
                               " does not follow the last step " + std::to_string(m.last_step));
    }
    m.write_series(0, p.x, p.y, p.z);
    m.write_series(1, p.vx, p.vy, p.vz);
    if (m.has_angular_velocity) m.write_series(2, p.wx, p.wy, p.wz);
    h5::set_rows(m.frame_step.get(), m.n_frames + 1);
    h5::set_rows(m.frame_time.get(), m.n_frames + 1);
    h5::write_rows(m.frame_step.get(), m.n_frames, 1, H5T_NATIVE_INT64, &frame.step);
    h5::write_rows(m.frame_time.get(), m.n_frames, 1, H5T_NATIVE_DOUBLE, &frame.time);
    ++m.n_frames;
    m.last_step = frame.step;
    if (m.options.flush_every > 0 && m.n_frames % static_cast<std::size_t>(m.options.flush_every) == 0) {
      m.flush();
    }
  });
}

void H5mdWriter::append_observables(std::int64_t step, double time, double kinetic_energy,
                                    std::int64_t drain_crossings) {
  Impl& m = *impl_;
  guarded(m.path, [&] {
    m.require_open();
    if (step <= m.last_ke_step) {
      throw std::runtime_error("kinetic energy step " + std::to_string(step) +
                               " does not follow the last step " + std::to_string(m.last_ke_step));
    }
    for (const Handle* d : {&m.ke_step, &m.ke_time, &m.ke_value}) h5::set_rows(d->get(), m.n_ke + 1);
    h5::write_rows(m.ke_step.get(), m.n_ke, 1, H5T_NATIVE_INT64, &step);
    h5::write_rows(m.ke_time.get(), m.n_ke, 1, H5T_NATIVE_DOUBLE, &time);
    h5::write_rows(m.ke_value.get(), m.n_ke, 1, H5T_NATIVE_DOUBLE, &kinetic_energy);
    if (m.drain_value.valid()) {
      h5::set_rows(m.drain_value.get(), m.n_ke + 1);
      h5::write_rows(m.drain_value.get(), m.n_ke, 1, H5T_NATIVE_INT64, &drain_crossings);
    }
    ++m.n_ke;
    m.last_ke_step = step;
  });
}

void H5mdWriter::set_steady_state_time(double time) {
  Impl& m = *impl_;
  guarded(m.path, [&] {
    m.require_open();
    h5::write_attribute(m.ke_group.get(), lay::kSteadyStateTime, time);
  });
}

void H5mdWriter::write_checkpoint(const Checkpoint& cp) {
  Impl& m = *impl_;
  guarded(m.path, [&] {
    m.require_open();
    m.reserve_space();
    const ParticleArrays& p = cp.frame.particles;
    const ContactHistory& h = cp.history;
    const int slot = m.latest_slot == 0 ? 1 : 0;
    const hid_t g = m.slot_group[slot].get();
    // Grow (never shrink) an array to n rows and write them.
    auto put = [&](const char* name, hid_t mem_type, std::size_t n, const void* data) {
      Handle ds = h5::open_dataset(g, name);
      if (h5::extent(ds.get()).at(0) < n) h5::set_rows(ds.get(), n);
      h5::write_rows(ds.get(), 0, n, mem_type, data);
    };
    put("id", H5T_NATIVE_INT64, p.size(), p.id.data());
    put("species", H5T_NATIVE_INT32, p.size(), p.species.data());
    const auto doubles = lay::particle_doubles(p);
    for (std::size_t i = 0; i < doubles.size(); ++i) {
      if (doubles[i]->size() != p.size()) {
        throw std::runtime_error(std::string("checkpoint array ") + lay::kParticleDoubles[i] +
                                 " has the wrong length");
      }
      put(lay::kParticleDoubles[i], H5T_NATIVE_DOUBLE, p.size(), doubles[i]->data());
    }
    put("id_i", H5T_NATIVE_INT64, h.size(), h.id_i.data());
    put("id_j", H5T_NATIVE_INT64, h.size(), h.id_j.data());
    const auto history = lay::history_doubles(h);
    for (std::size_t i = 0; i < history.size(); ++i) {
      if (history[i]->size() != h.size() || h.id_j.size() != h.size()) {
        throw std::runtime_error("checkpoint contact history arrays differ in length");
      }
      put(lay::kHistoryDoubles[i], H5T_NATIVE_DOUBLE, h.size(), history[i]->data());
    }
    put("engine_state", H5T_NATIVE_UINT8, cp.engine_state.size(), cp.engine_state.data());
    h5::write_attribute(g, "step", cp.frame.step);
    h5::write_attribute(g, "time", cp.frame.time);
    h5::write_attribute(g, "n_particles", static_cast<std::int64_t>(p.size()));
    h5::write_attribute(g, "n_contacts", static_cast<std::int64_t>(h.size()));
    h5::write_attribute(g, "n_engine_bytes", static_cast<std::int64_t>(cp.engine_state.size()));
    h5::write_attribute(g, "has_angular_velocity", std::int64_t{cp.frame.has_angular_velocity ? 1 : 0});
    const Box& b = cp.frame.box;
    h5::write_attribute(g, "box_lo", std::vector<double>(b.lo.begin(), b.lo.end()));
    h5::write_attribute(g, "box_hi", std::vector<double>(b.hi.begin(), b.hi.end()));
    h5::write_attribute(g, "box_periodic",
                        std::vector<std::int32_t>{b.periodic[0], b.periodic[1], b.periodic[2]});
    // The slot is durable before it is named latest.
    m.flush();
    h5::write_attribute(m.checkpoint_group.get(), lay::kLatestSlot, std::int64_t{slot});
    m.flush_file();
    m.latest_slot = slot;
  });
}

void H5mdWriter::flush() {
  guarded(impl_->path, [&] { impl_->flush(); });
}

void H5mdWriter::close() {
  guarded(impl_->path, [&] { impl_->close(); });
}

std::size_t H5mdWriter::num_frames() const { return impl_->n_frames; }
std::size_t H5mdWriter::num_kinetic_energy_samples() const { return impl_->n_ke; }
std::int64_t H5mdWriter::last_step() const { return impl_->last_step; }
const std::string& H5mdWriter::path() const { return impl_->path; }

}  // namespace powderflow::io
