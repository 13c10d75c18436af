// Fault (2): the disk fills up during `powderflow run`. Two ways: a small
// tmpfs (real ENOSPC; needs mount privileges, skipped otherwise) and
// RLIMIT_FSIZE in the child with SIGXFSZ ignored (writes beyond the limit fail
// with EFBIG; works for every user). Either way: a clear error naming the
// file, a non-zero exit, and a file whose every visible frame is complete.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/resource.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <map>

#include "io/h5md_reader.h"
#include "tests/reliability/run_program.h"

namespace powderflow::reliability {
namespace {

std::vector<std::string> run_args(const std::string& output) {
  // Frames every 0.002 tau (51 frames, uncompressed): the disk fills midway.
  return {"run", demo_scene(), "-o", output, "--threads", "1", "--quiet", "--set", "run.compression=0",
          "--set", "fill.settle_time=0.05", "--set", "run.duration=0.1", "--set", "run.output_interval=0.002"};
}

// Space the writer allocates ahead of HDF5 for 273 particles (io/h5md_writer.cpp).
constexpr double kAhead = 1.2 * 1024 * 1024;

struct Reference {
  std::uintmax_t bytes = 0;
  std::map<std::int64_t, io::Frame> frames;
};

const Reference& reference() {
  static const Reference ref = [] {
    ScratchDir dir("disk_full_ref");
    const ProgramResult r = run_program(run_args(dir.file("ref.h5")));
    EXPECT_EQ(r.exit_code, 0) << r.output;
    Reference out;
    out.bytes = std::filesystem::file_size(dir.file("ref.h5"));
    const io::H5mdReader reader(dir.file("ref.h5"));
    for (std::size_t k = 0; k < reader.num_frames(); ++k) {
      io::Frame f = reader.read_frame(k);
      out.frames.emplace(f.step, std::move(f));
    }
    return out;
  }();
  return ref;
}

// The failed run: clear error, and the file holds only complete frames.
// Returns the number of frames the file kept.
std::size_t expect_clean_failure(const ProgramResult& r, const std::string& path) {
  EXPECT_FALSE(r.timed_out) << r.output;
  EXPECT_EQ(r.signal, 0) << "killed by signal " << r.signal << "\n" << r.output;
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find(path), std::string::npos) << "the error must name the file:\n" << r.output;
  EXPECT_EQ(r.output.find("HDF5-DIAG"), std::string::npos) << "raw HDF5 error stack:\n" << r.output;
  EXPECT_NE(r.output.find("disk full"), std::string::npos) << r.output;
  if (!std::filesystem::exists(path)) return 0;  // a file it could not even create is removed
  try {
    const io::H5mdReader reader(path);
    const auto& ref = reference();
    for (std::size_t k = 0; k < reader.num_frames(); ++k) {
      const io::Frame f = reader.read_frame(k);
      if (!ref.frames.count(f.step)) {
        ADD_FAILURE() << "frame at step " << f.step << " is not in the reference run";
        return 0;
      }
      const io::Frame& g = ref.frames.at(f.step);
      EXPECT_EQ(f.particles.x, g.particles.x) << "frame " << k;
      EXPECT_EQ(f.particles.vz, g.particles.vz) << "frame " << k;
    }
    std::cout << "disk full after " << reader.num_frames() << " of " << ref.frames.size()
              << " frames: every visible frame complete\n";
    return reader.num_frames();
  } catch (const std::runtime_error& e) {
    ADD_FAILURE() << "the frames written before the disk filled are lost: " << e.what();
  }
  return 0;
}

TEST(DiskFull, FileSizeLimitGivesAClearErrorAndCompleteFrames) {
  const auto& ref = reference();
  ASSERT_GT(ref.bytes, 0u);
  std::size_t most_frames_kept = 0;
  // The writer allocates ~1.2 MiB ahead of HDF5; limits
  // from before the first frame to late in the run.
  for (const double extra : {0.0, 0.3, 0.55}) {
    ScratchDir dir("disk_full_fsize");
    const std::string path = dir.file("run.h5");
    const rlim_t limit = static_cast<rlim_t>(0.3 * static_cast<double>(ref.bytes) +
                                             (extra > 0 ? extra * static_cast<double>(ref.bytes) + kAhead : 0.0));
    ProgramOptions opt;
    opt.in_child = [limit] {
      ::signal(SIGXFSZ, SIG_IGN);
      const rlimit lim{limit, limit};
      ::setrlimit(RLIMIT_FSIZE, &lim);
    };
    SCOPED_TRACE("RLIMIT_FSIZE = " + std::to_string(limit) + " bytes; finished file " + std::to_string(ref.bytes));
    most_frames_kept = std::max(most_frames_kept, expect_clean_failure(run_program(run_args(path), opt), path));
  }
  // At least one limit fell after some frames: those frames survived intact.
  EXPECT_GE(most_frames_kept, 5u);
}

TEST(DiskFull, SmallTmpfsGivesAClearErrorAndCompleteFrames) {
  const auto& ref = reference();
  ScratchDir dir("disk_full_tmpfs");
  const std::string mount_point = dir.file("disk");
  std::filesystem::create_directory(mount_point);
  // The run fills it midway.
  const std::string size = "size=" + std::to_string(static_cast<std::uint64_t>(0.6 * static_cast<double>(ref.bytes) + kAhead));
  if (::mount("tmpfs", mount_point.c_str(), "tmpfs", 0, size.c_str()) != 0) {
    GTEST_SKIP() << "cannot mount a tmpfs (" << std::strerror(errno)
                 << "; needs root): the RLIMIT_FSIZE test covers the same path";
  }
  const std::string path = mount_point + "/run.h5";
  const ProgramResult r = run_program(run_args(path));
  expect_clean_failure(r, path);
  ::umount(mount_point.c_str());
}

}  // namespace
}  // namespace powderflow::reliability
