#include "viz/vtk_export.h"

#include <gtest/gtest.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkFieldData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkStringArray.h>
#include <vtkXMLDataElement.h>
#include <vtkXMLDataParser.h>
#include <vtkXMLPolyDataReader.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "tests/viz/test_frames.h"

namespace powderflow::viz {
namespace {

namespace fs = std::filesystem;
using testing::make_frame;

fs::path temp_dir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("powderflow_viz_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

vtkSmartPointer<vtkPolyData> read_vtp(const fs::path& path) {
  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName(path.c_str());
  reader->Update();
  EXPECT_EQ(reader->GetErrorCode(), 0u) << path;
  return reader->GetOutput();
}

std::string slurp(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(WriteParticlesVtp, ReadsBackWithEveryArrayAndValue) {
  const auto dir = temp_dir("particles");
  const io::Frame frame = make_frame({{0.5, 0.25, 1.0, 0.5, io::kBulk},
                                      {1.5, 0.75, 2.0, 0.05, io::kLubricant},
                                      {2.5, 1.25, 0.2, 0.5, io::kBed}},
                                     12.5);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  write_particles_vtp(frame, {{"coverage", {0.75, nan, 0.0}}, {"coordination", {6, 3, 4}}},
                      dir / "frame.vtp");

  // Inline binary + zlib, not appended (ParaView 5.11 + Debian expat).
  const std::string text = slurp(dir / "frame.vtp");
  EXPECT_EQ(text.find("AppendedData"), std::string::npos);
  EXPECT_NE(text.find("format=\"binary\""), std::string::npos);
  EXPECT_NE(text.find("vtkZLibDataCompressor"), std::string::npos);

  auto poly = read_vtp(dir / "frame.vtp");
  ASSERT_EQ(poly->GetNumberOfPoints(), 3);
  EXPECT_EQ(poly->GetNumberOfVerts(), 3);  // Point Gaussian and imposters need vertex cells
  auto* pd = poly->GetPointData();
  for (const char* name :
       {"id", "species", "radius", "velocity", "angular_velocity", "coverage", "coordination"}) {
    EXPECT_NE(pd->GetArray(name), nullptr) << name;
  }
  const auto& p = frame.particles;
  for (vtkIdType i = 0; i < 3; ++i) {
    double x[3];
    poly->GetPoint(i, x);
    EXPECT_EQ(x[0], p.x[i]);
    EXPECT_EQ(x[1], p.y[i]);
    EXPECT_EQ(x[2], p.z[i]);
    EXPECT_EQ(pd->GetArray("id")->GetTuple1(i), static_cast<double>(p.id[i]));
    EXPECT_EQ(pd->GetArray("species")->GetTuple1(i), p.species[i]);
    EXPECT_EQ(pd->GetArray("radius")->GetTuple1(i), p.radius[i]);
    const double* v = pd->GetArray("velocity")->GetTuple3(i);
    EXPECT_EQ(v[0], p.vx[i]);
    EXPECT_EQ(v[1], p.vy[i]);
    EXPECT_EQ(v[2], p.vz[i]);
    const double* w = pd->GetArray("angular_velocity")->GetTuple3(i);
    EXPECT_EQ(w[0], p.wx[i]);
    EXPECT_EQ(w[1], p.wy[i]);
    EXPECT_EQ(w[2], p.wz[i]);
  }
  EXPECT_EQ(pd->GetArray("coverage")->GetTuple1(0), 0.75);
  EXPECT_TRUE(std::isnan(pd->GetArray("coverage")->GetTuple1(1)));
  EXPECT_EQ(pd->GetArray("coordination")->GetTuple1(2), 4.0);
  EXPECT_STREQ(pd->GetScalars()->GetName(), "radius");
  EXPECT_EQ(poly->GetFieldData()->GetArray("TimeValue")->GetTuple1(0), 12.5);
  auto* names = vtkStringArray::SafeDownCast(poly->GetFieldData()->GetAbstractArray("species_names"));
  ASSERT_NE(names, nullptr);
  EXPECT_EQ(names->GetValue(io::kLubricant), "lubricant");
  fs::remove_all(dir);
}

TEST(WriteParticlesVtp, RejectsExtraArrayOfWrongLength) {
  const auto dir = temp_dir("wrong_length");
  const io::Frame frame = make_frame({{0, 0, 0, 0.5, io::kBulk}});
  EXPECT_THROW(write_particles_vtp(frame, {{"coverage", {1.0, 2.0}}}, dir / "f.vtp"), std::runtime_error);
  fs::remove_all(dir);
}

TEST(WritePvd, ListsEveryFileWithItsTime) {
  const auto dir = temp_dir("pvd");
  const std::vector<double> times = {0.0, 0.5, 1.25};
  std::vector<PvdEntry> entries;
  for (std::size_t k = 0; k < times.size(); ++k) {
    const std::string name = "frames/frame_" + std::to_string(k) + ".vtp";
    write_particles_vtp(make_frame({{0, 0, 0, 0.5, io::kBulk}, {1, 0, 0, 0.5, io::kBulk}}, times[k]), {},
                        dir / name);
    entries.push_back({times[k], name});
  }
  write_pvd(entries, dir / "series.pvd");

  // VTK 9.1 has no .pvd reader (ParaView's vtkPVDReader): parse the XML and
  // open every file it names.
  vtkNew<vtkXMLDataParser> parser;
  parser->SetFileName((dir / "series.pvd").c_str());
  ASSERT_EQ(parser->Parse(), 1);
  vtkXMLDataElement* root = parser->GetRootElement();
  EXPECT_STREQ(root->GetName(), "VTKFile");
  EXPECT_STREQ(root->GetAttribute("type"), "Collection");
  vtkXMLDataElement* collection = root->FindNestedElementWithName("Collection");
  ASSERT_NE(collection, nullptr);
  ASSERT_EQ(collection->GetNumberOfNestedElements(), 3);
  for (int k = 0; k < 3; ++k) {
    vtkXMLDataElement* dataset = collection->GetNestedElement(k);
    EXPECT_STREQ(dataset->GetName(), "DataSet");
    double t = -1;
    ASSERT_TRUE(dataset->GetScalarAttribute("timestep", t));
    EXPECT_EQ(t, times[k]);
    auto poly = read_vtp(dir / dataset->GetAttribute("file"));
    EXPECT_EQ(poly->GetNumberOfPoints(), 2);
    EXPECT_EQ(poly->GetFieldData()->GetArray("TimeValue")->GetTuple1(0), times[k]);
  }
  fs::remove_all(dir);
}

TEST(WriteContactsVtp, LinesJoinCentresAndPeriodicContactsReachTheImage) {
  const auto dir = temp_dir("contacts");
  // Box x length 4 (periodic): ids 10 and 11 touch across x = 0 / x = 4.
  const io::Frame frame = make_frame({{0.2, 1.0, 1.0, 0.5, io::kBulk},
                                      {3.9, 1.0, 1.0, 0.05, io::kLubricant},
                                      {1.0, 1.0, 1.0, 0.5, io::kBulk}});
  write_contacts_vtp(frame, {{10, 12}, {10, 11}}, dir / "contacts.vtp");
  auto poly = read_vtp(dir / "contacts.vtp");
  ASSERT_EQ(poly->GetNumberOfLines(), 2);
  EXPECT_EQ(poly->GetNumberOfPoints(), 4);  // three centres + one image
  vtkNew<vtkIdList> ends;
  poly->GetLines()->InitTraversal();
  double a[3], b[3];

  poly->GetLines()->GetNextCell(ends);
  poly->GetPoint(ends->GetId(0), a);
  poly->GetPoint(ends->GetId(1), b);
  EXPECT_EQ(a[0], 0.2);
  EXPECT_EQ(b[0], 1.0);

  poly->GetLines()->GetNextCell(ends);
  poly->GetPoint(ends->GetId(0), a);
  poly->GetPoint(ends->GetId(1), b);
  EXPECT_EQ(a[0], 0.2);
  EXPECT_NEAR(b[0], 3.9 - 4.0, 1e-12);  // the image of 11 next to 10
  EXPECT_EQ(b[2], 1.0);

  auto* cd = poly->GetCellData();
  EXPECT_EQ(cd->GetArray("periodic")->GetTuple1(0), 0);
  EXPECT_EQ(cd->GetArray("periodic")->GetTuple1(1), 1);
  EXPECT_EQ(cd->GetArray("pair_type")->GetTuple1(0), io::kBulk * 3 + io::kBulk);
  EXPECT_EQ(cd->GetArray("pair_type")->GetTuple1(1), io::kBulk * 3 + io::kLubricant);
  auto* names = vtkStringArray::SafeDownCast(poly->GetFieldData()->GetAbstractArray("pair_type_names"));
  ASSERT_NE(names, nullptr);
  EXPECT_EQ(names->GetValue(io::kBulk * 3 + io::kLubricant), "bulk-lubricant");
  fs::remove_all(dir);
}

TEST(WriteContactsVtp, UnknownIdIsAnError) {
  const auto dir = temp_dir("contacts_bad");
  const io::Frame frame = make_frame({{0.2, 1.0, 1.0, 0.5, io::kBulk}});
  try {
    write_contacts_vtp(frame, {{10, 99}}, dir / "c.vtp");
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("99"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace powderflow::viz
