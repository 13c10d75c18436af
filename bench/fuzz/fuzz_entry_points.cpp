#include "bench/fuzz/fuzz_entry_points.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <typeinfo>

#include "io/h5md_reader.h"
#include "io/liggghts_dump.h"
#include "io/scene.h"

namespace powderflow::fuzz {
namespace {

[[noreturn]] void finding(const std::string& what) {
  std::fprintf(stderr, "fuzz finding: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

void write_bytes(const std::string& path, const std::uint8_t* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) finding("cannot write the scratch file " + path);
}

// Error messages must say which file they are about.
void expect_names_file(const std::exception& e, const std::string& path) {
  if (std::string(e.what()).find(path) == std::string::npos) {
    finding(std::string(typeid(e).name()) + " without the file name: " + e.what());
  }
}

void check_frame(const io::Frame& frame, const char* reader) {
  const std::size_t n = frame.particles.x.size();
  const auto& p = frame.particles;
  if (p.y.size() != n || p.z.size() != n || p.vx.size() != n || p.vy.size() != n || p.vz.size() != n ||
      p.radius.size() != n || p.species.size() != n || p.id.size() != n) {
    finding(std::string(reader) + " returned a frame with inconsistent array sizes");
  }
}

}  // namespace

std::string scratch_file(const std::string& stem) {
  const std::string dir = std::filesystem::is_directory("/dev/shm") ? "/dev/shm" : "/tmp";
  return dir + "/powderflow_fuzz_" + stem + "_" + std::to_string(getpid());
}

void scene_one_input(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  io::Scene scene;
  try {
    scene = io::parse_scene(text, "fuzz.ini");
  } catch (const io::SceneError& e) {
    expect_names_file(e, "fuzz.ini");
    return;
  } catch (const std::exception& e) {
    finding(std::string("parse_scene threw ") + typeid(e).name() + " instead of SceneError: " + e.what());
  }
  const std::string ini = io::to_ini(scene);
  try {
    const std::string again = io::to_ini(io::parse_scene(ini, "resolved.ini"));
    if (again != ini) finding("to_ini(parse_scene(to_ini(scene))) differs from to_ini(scene)");
  } catch (const std::exception& e) {
    finding(std::string("the resolved scene does not parse back: ") + e.what() + "\n" + ini);
  }
}

void liggghts_dump_one_input(const std::uint8_t* data, std::size_t size, const std::string& scratch_path) {
  write_bytes(scratch_path, data, size);
  try {
    io::LiggghtsDumpReader reader(scratch_path);
    io::Frame frame;
    while (reader.next(frame)) check_frame(frame, "LiggghtsDumpReader");
    io::first_liggghts_timestep(scratch_path);
  } catch (const std::bad_alloc&) {
    finding("LiggghtsDumpReader: std::bad_alloc (a size field trusted before it was checked)");
  } catch (const std::exception& e) {
    expect_names_file(e, scratch_path);
  }
}

void h5md_reader_one_input(const std::uint8_t* data, std::size_t size, const std::string& scratch_path) {
  write_bytes(scratch_path, data, size);
  try {
    io::H5mdReader reader(scratch_path);
    for (std::size_t k = 0; k < reader.num_frames(); ++k) check_frame(reader.read_frame(k), "H5mdReader");
    reader.kinetic_energy();
    reader.drain_crossings();
    reader.steady_state_time();
    if (reader.has_checkpoint()) reader.read_checkpoint();
  } catch (const std::bad_alloc&) {
    finding("H5mdReader: std::bad_alloc (a size in the file trusted before it was checked)");
  } catch (const std::exception& e) {
    expect_names_file(e, scratch_path);
  }
}

}  // namespace powderflow::fuzz
