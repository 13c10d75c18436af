// The entry points the fuzz targets (bench/fuzz/fuzz_*.cpp) and the
// regression test (tests/reliability/fuzz_regression_test.cpp) share, so a
// kept crashing input replays exactly what the fuzzer ran. Each returns
// normally on success or on the clear error the parser promises, and calls
// std::abort() (a finding) on any other outcome.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace powderflow::fuzz {

// io::parse_scene on the bytes as scene text. Bad input must give an
// io::SceneError; a scene that parses must survive io::to_ini and parse
// back to the same INI text.
void scene_one_input(const std::uint8_t* data, std::size_t size);

// io::LiggghtsDumpReader on the bytes written to `scratch_path`, every frame
// read. Errors must be std::runtime_error whose message names the file;
// frames must have consistent array sizes.
void liggghts_dump_one_input(const std::uint8_t* data, std::size_t size, const std::string& scratch_path);

// io::H5mdReader on the bytes written to `scratch_path`: every frame, the
// kinetic energy series and the checkpoint read. Errors must be
// std::runtime_error whose message names the file.
void h5md_reader_one_input(const std::uint8_t* data, std::size_t size, const std::string& scratch_path);

// A scratch file name unique to this process (in /dev/shm when it exists).
std::string scratch_file(const std::string& stem);

}  // namespace powderflow::fuzz
