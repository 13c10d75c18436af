// Fault (4): a read-only output directory, a missing input and a trajectory
// from a newer format version give a clear error that names the file and a
// non-zero exit status (the real program).
#include <gtest/gtest.h>
#include <grp.h>
#include <hdf5.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "tests/reliability/run_program.h"
#include "tests/reliability/trajectory_fixture.h"

namespace powderflow::reliability {
namespace {

void expect_clear_error(const std::vector<std::string>& args, const std::string& file,
                        const std::string& reason, const ProgramOptions& opt = {}) {
  const ProgramResult r = run_program(args, opt);
  SCOPED_TRACE(command_text(args));
  EXPECT_FALSE(r.timed_out);
  EXPECT_EQ(r.signal, 0) << r.output;
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find(file), std::string::npos) << "the error must name " << file << ":\n" << r.output;
  EXPECT_NE(r.output.find(reason), std::string::npos) << "expected '" << reason << "':\n" << r.output;
  EXPECT_EQ(r.output.find("HDF5-DIAG"), std::string::npos) << "raw HDF5 error stack:\n" << r.output;
}

TEST(BadInput, MissingInputsAreNamed) {
  ScratchDir dir("missing");
  const std::string scene = dir.file("no_such_scene.ini");
  const std::string traj = dir.file("no_such_run.h5");
  expect_clear_error({"run", scene, "-o", dir.file("out.h5")}, scene, "");
  EXPECT_FALSE(std::filesystem::exists(dir.file("out.h5")));
  expect_clear_error({"run", "--restart", traj}, traj, "no such file");
  expect_clear_error({"info", traj}, traj, "no such file");
  expect_clear_error({"export-vtk", traj, "--out", dir.file("vtk")}, traj, "");
  expect_clear_error({"analyze", traj, "--out", dir.file("analysis")}, traj, "");
  expect_clear_error({"export-liggghts", scene, "-o", dir.file("in.scene")}, scene, "");
}

// A copy of the demo trajectory claiming format (2, 0).
std::string newer_format_copy(const ScratchDir& dir) {
  const std::string path = dir.file("newer.h5");
  std::filesystem::copy_file(demo_trajectory(), path);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  EXPECT_GE(file, 0);
  const hid_t attr = H5Aopen(file, "powderflow_format_version", H5P_DEFAULT);
  EXPECT_GE(attr, 0);
  const int version[2] = {2, 0};
  EXPECT_GE(H5Awrite(attr, H5T_NATIVE_INT, version), 0);
  H5Aclose(attr);
  H5Fclose(file);
  return path;
}

TEST(BadInput, NewerTrajectoryFormatIsRefused) {
  ScratchDir dir("newer");
  const std::string path = newer_format_copy(dir);
  const std::string reason = "newer than this build reads";
  expect_clear_error({"info", path}, path, reason);
  expect_clear_error({"run", "--restart", path, "--quiet"}, path, reason);
  expect_clear_error({"export-vtk", path, "--out", dir.file("vtk")}, path, reason);
  expect_clear_error({"analyze", path, "--out", dir.file("analysis")}, path, reason);
  expect_clear_error({"render", path, "-o", dir.file("snap.png")}, path, reason);
}

// A directory the program cannot write to. Root ignores permission bits, so
// as root a read-only tmpfs is mounted, or failing that the child drops to
// user nobody; other users get a 0555 directory.
struct ReadOnlyDir {
  std::string path;
  ProgramOptions options;
  bool mounted = false;
  std::string skip_reason;

  explicit ReadOnlyDir(const ScratchDir& dir) : path(dir.file("readonly")) {
    std::filesystem::create_directory(path);
    if (::geteuid() != 0) {
      ::chmod(path.c_str(), 0555);
      return;
    }
    if (::mount("tmpfs", path.c_str(), "tmpfs", MS_RDONLY, "size=64k") == 0) {
      mounted = true;
      return;
    }
    // nobody must reach the program and the scene: every parent directory
    // searchable by others (true on this project's machines, checked here).
    for (const std::string& p : {std::string(POWDERFLOW_BINARY), demo_scene()}) {
      if (::access(p.c_str(), R_OK) != 0) skip_reason = "cannot check access for " + p;
    }
    ::chmod(path.c_str(), 0755);  // owned by root: nobody cannot write
    options.in_child = [] {
      const gid_t nobody_group = 65534;
      ::setgroups(0, nullptr);
      if (::setgid(nobody_group) != 0 || ::setuid(65534) != 0) ::_exit(125);
    };
  }
  ~ReadOnlyDir() {
    if (mounted) ::umount(path.c_str());
    ::chmod(path.c_str(), 0755);
  }
};

TEST(BadInput, ReadOnlyOutputDirectoryIsAClearError) {
  ScratchDir dir("readonly");
  ReadOnlyDir ro(dir);
  if (!ro.skip_reason.empty()) GTEST_SKIP() << ro.skip_reason;
  std::cout << "read-only directory by " << (ro.mounted ? "a read-only tmpfs" :
                                             ::geteuid() == 0 ? "running as nobody" : "mode 0555") << "\n";
  const std::string out = ro.path + "/run.h5";
  expect_clear_error({"run", demo_scene(), "-o", out, "--quiet"}, out, "", ro.options);
  const std::string deck = ro.path + "/in.scene";
  // it writes data.scene first: the message names that file in the directory
  expect_clear_error({"export-liggghts", demo_scene(), "-o", deck, "--unsettled"}, ro.path, "", ro.options);
  const std::string vtk = ro.path + "/vtk";
  std::filesystem::copy_file(demo_trajectory(), dir.file("demo.h5"));
  ::chmod(dir.path().c_str(), 0755);
  ::chmod(dir.file("demo.h5").c_str(), 0644);
  expect_clear_error({"export-vtk", dir.file("demo.h5"), "--out", vtk}, vtk, "", ro.options);
  const std::string analysis = ro.path + "/analysis";
  expect_clear_error({"analyze", dir.file("demo.h5"), "--out", analysis, "--all"}, analysis, "", ro.options);
}

}  // namespace
}  // namespace powderflow::reliability
