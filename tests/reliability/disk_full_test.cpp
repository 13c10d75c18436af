// Fault (2): the disk fills up during `powderflow run`. Two ways: a small
// tmpfs (real ENOSPC; needs mount privileges, skipped otherwise) and
// RLIMIT_FSIZE in the child with SIGXFSZ ignored (writes beyond the limit fail
// with EFBIG; works for every user). Either way: a clear error naming the
// file, a non-zero exit, and a file whose every visible frame is complete.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/resource.h>

#include <cstring>
#include <filesystem>
#include <map>

#include "io/h5md_reader.h"
#include "tests/reliability/run_program.h"

namespace powderflow::reliability {
namespace {

std::vector<std::string> run_args(const std::string& output) {
  std::vector<std::string> args{"run", demo_scene(), "-o", output, "--threads", "1", "--quiet",
                                "--set", "run.compression=0"};
  const auto extra = short_demo_overrides();
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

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
void expect_clean_failure(const ProgramResult& r, const std::string& path) {
  ASSERT_FALSE(r.timed_out) << r.output;
  EXPECT_EQ(r.signal, 0) << "killed by signal " << r.signal << "\n" << r.output;
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find(path), std::string::npos) << "the error must name the file:\n" << r.output;
  EXPECT_EQ(r.output.find("HDF5-DIAG"), std::string::npos) << "raw HDF5 error stack:\n" << r.output;
  if (!std::filesystem::exists(path)) return;  // a file it could not even create is removed
  try {
    const io::H5mdReader reader(path);
    const auto& ref = reference();
    for (std::size_t k = 0; k < reader.num_frames(); ++k) {
      const io::Frame f = reader.read_frame(k);
      ASSERT_TRUE(ref.frames.count(f.step)) << "frame at step " << f.step;
      const io::Frame& g = ref.frames.at(f.step);
      EXPECT_EQ(f.particles.x, g.particles.x) << "frame " << k;
      EXPECT_EQ(f.particles.vz, g.particles.vz) << "frame " << k;
    }
    std::cout << "disk full after " << reader.num_frames() << " of " << ref.frames.size()
              << " frames: every visible frame complete\n";
  } catch (const std::runtime_error& e) {
    // Acceptable only as a clear refusal naming the file.
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    std::cout << "disk full: the file does not open: " << e.what() << "\n";
  }
}

TEST(DiskFull, FileSizeLimitGivesAClearErrorAndCompleteFrames) {
  const auto& ref = reference();
  ASSERT_GT(ref.bytes, 0u);
  for (const double fraction : {0.1, 0.5, 0.9}) {
    ScratchDir dir("disk_full_fsize");
    const std::string path = dir.file("run.h5");
    const rlim_t limit = static_cast<rlim_t>(fraction * static_cast<double>(ref.bytes));
    ProgramOptions opt;
    opt.in_child = [limit] {
      ::signal(SIGXFSZ, SIG_IGN);
      const rlimit lim{limit, limit};
      ::setrlimit(RLIMIT_FSIZE, &lim);
    };
    SCOPED_TRACE("RLIMIT_FSIZE = " + std::to_string(limit) + " bytes of " + std::to_string(ref.bytes));
    expect_clean_failure(run_program(run_args(path), opt), path);
  }
}

TEST(DiskFull, SmallTmpfsGivesAClearErrorAndCompleteFrames) {
  const auto& ref = reference();
  ScratchDir dir("disk_full_tmpfs");
  const std::string mount_point = dir.file("disk");
  std::filesystem::create_directory(mount_point);
  // Half the finished file: the run fills it midway.
  const std::string size = "size=" + std::to_string(ref.bytes / 2);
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
