// The export-vtk subcommand end to end: H5MD in, files ParaView opens out.
#include <gtest/gtest.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkFieldData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkXMLDataElement.h>
#include <vtkXMLDataParser.h>
#include <vtkXMLPolyDataReader.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "io/shell_word.h"
#include "tests/viz/test_frames.h"

namespace powderflow::viz {
namespace {

namespace fs = std::filesystem;
using io::shell_word;
using testing::make_frame;
using testing::moved;

int run(const std::string& args) {
  const std::string command = shell_word(POWDERFLOW_BINARY) + " export-vtk " + args;
  return std::system(command.c_str());
}

class ExportVtk : public ::testing::Test {
 protected:
  void SetUp() override {
    // A space in the name: the commands must quote their paths.
    dir_ = fs::temp_directory_path() / ("powderflow export_vtk_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    // Box x length 4, periodic: ids 10 and 11 touch across x = 0.
    const io::Frame first = make_frame({{0.2, 1.0, 1.0, 0.5, io::kBulk},
                                        {3.9, 1.0, 1.0, 0.05, io::kLubricant},
                                        {1.0, 1.0, 1.0, 0.5, io::kBulk}},
                                       0.5);
    for (int k = 0; k < 5; ++k) frames_.push_back(moved(first, 0, 0.01 * k, 0.5 + 0.25 * k));
    testing::write_trajectory(dir_ / "run.h5", frames_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  vtkSmartPointer<vtkPolyData> read_vtp(const fs::path& path) {
    vtkNew<vtkXMLPolyDataReader> reader;
    reader->SetFileName(path.c_str());
    reader->Update();
    EXPECT_EQ(reader->GetErrorCode(), 0u) << path;
    return reader->GetOutput();
  }

  fs::path dir_;
  std::vector<io::Frame> frames_;
};

TEST_F(ExportVtk, FrameRangeWithCoverageAndContacts) {
  std::ofstream(dir_ / "coverage.csv") << "frame,id,coverage\n1,10,0.5\n1,12,0.25\n3,10,0.75\n";
  std::ofstream(dir_ / "contacts.csv") << "frame,i,j,type\n1,10,12,pp\n3,10,11,pl\n3,10,12,pp\n";
  ASSERT_EQ(run(shell_word(dir_ / "run.h5") + " --out " + shell_word(dir_ / "vtk") +
                " --frames 1:5 --every 2 --coverage " + shell_word(dir_ / "coverage.csv") + " --contacts " +
                shell_word(dir_ / "contacts.csv")),
            0);
  // --frames 1:5 --every 2 selects frames 1 and 3.
  vtkNew<vtkXMLDataParser> parser;
  parser->SetFileName((dir_ / "vtk" / "particles.pvd").c_str());
  ASSERT_EQ(parser->Parse(), 1);
  vtkXMLDataElement* collection = parser->GetRootElement()->FindNestedElementWithName("Collection");
  ASSERT_EQ(collection->GetNumberOfNestedElements(), 2);
  const int expected[2] = {1, 3};
  for (int n = 0; n < 2; ++n) {
    const int k = expected[n];
    vtkXMLDataElement* entry = collection->GetNestedElement(n);
    double t = -1;
    entry->GetScalarAttribute("timestep", t);
    EXPECT_EQ(t, frames_[k].time);
    auto poly = read_vtp(dir_ / "vtk" / entry->GetAttribute("file"));
    ASSERT_EQ(poly->GetNumberOfPoints(), 3);
    double x[3];
    poly->GetPoint(2, x);
    EXPECT_EQ(x[2], frames_[k].particles.z[2]);
    auto* coverage = poly->GetPointData()->GetArray("coverage");
    ASSERT_NE(coverage, nullptr);
    EXPECT_EQ(coverage->GetTuple1(0), k == 1 ? 0.5 : 0.75);
    EXPECT_TRUE(std::isnan(coverage->GetTuple1(1)));
  }
  auto contacts = read_vtp(dir_ / "vtk" / "contacts_000003.vtp");
  EXPECT_EQ(contacts->GetNumberOfLines(), 2);
  EXPECT_EQ(contacts->GetCellData()->GetArray("periodic")->GetTuple1(0), 1);
  EXPECT_TRUE(fs::exists(dir_ / "vtk" / "contacts.pvd"));
}

TEST_F(ExportVtk, ReadsTheDirectoryAnalyzeContactsWrites) {
  // powderflow analyze --contacts: contacts/contacts_STEP.csv per instant;
  // here only frame 2 (step 1000) was analysed.
  fs::create_directories(dir_ / "analysis" / "contacts");
  std::ofstream(dir_ / "analysis" / "contacts" / ("contacts_" + std::to_string(frames_[2].step) + ".csv"))
      << "id_i,id_j,species_i,species_j,gap,overlap\n10,12,bulk,bulk,-0.001,1\n10,11,bulk,lubricant,0.01,0\n";
  ASSERT_EQ(run(shell_word(dir_ / "run.h5") + " --out " + shell_word(dir_ / "vtk") + " --contacts " +
                shell_word(dir_ / "analysis" / "contacts") + " >/dev/null"),
            0);
  EXPECT_TRUE(fs::exists(dir_ / "vtk" / "particles_000004.vtp"));
  EXPECT_FALSE(fs::exists(dir_ / "vtk" / "contacts_000001.vtp"));
  auto contacts = read_vtp(dir_ / "vtk" / "contacts_000002.vtp");
  ASSERT_EQ(contacts->GetNumberOfLines(), 1);  // the near miss is not a contact
  EXPECT_EQ(contacts->GetCellData()->GetArray("gap")->GetTuple1(0), -0.001);
}

TEST_F(ExportVtk, XdmfSidecarNextToTheTrajectory) {
  ASSERT_EQ(run(shell_word(dir_ / "run.h5") + " --xdmf"), 0);
  vtkNew<vtkXMLDataParser> parser;
  parser->SetFileName((dir_ / "run.xmf").c_str());
  ASSERT_EQ(parser->Parse(), 1);
  vtkXMLDataElement* series =
      parser->GetRootElement()->FindNestedElementWithName("Domain")->FindNestedElementWithName("Grid");
  EXPECT_EQ(series->GetNumberOfNestedElements(), 5);
  EXPECT_FALSE(fs::exists(dir_ / "vtk"));
}

TEST_F(ExportVtk, BadInputFailsWithAMessage) {
  // Each must exit 1 (a clear error), never crash.
  EXPECT_EQ(WEXITSTATUS(run(shell_word(dir_ / "missing.h5") + " --out " + shell_word(dir_) + " 2>/dev/null")),
            1);
  EXPECT_EQ(WEXITSTATUS(run(shell_word(dir_ / "run.h5") + " 2>/dev/null")), 1);  // nothing to do
  EXPECT_EQ(WEXITSTATUS(run(shell_word(dir_ / "run.h5") + " --out " + shell_word(dir_) +
                            " --frames 7:9 2>/dev/null")),
            1);
  std::ofstream(dir_ / "bad.csv") << "frame,id,cover\n0,10,1\n";
  EXPECT_EQ(WEXITSTATUS(run(shell_word(dir_ / "run.h5") + " --out " + shell_word(dir_) + " --coverage " +
                            shell_word(dir_ / "bad.csv") + " 2>/dev/null")),
            1);
}

}  // namespace
}  // namespace powderflow::viz
