#include "viz/xdmf_writer.h"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <vtkNew.h>
#include <vtkXMLDataElement.h>
#include <vtkXMLDataParser.h>

#include <filesystem>
#include <sstream>

#include "io/h5md_reader.h"
#include "tests/viz/test_frames.h"

namespace powderflow::viz {
namespace {

namespace fs = std::filesystem;
using testing::make_frame;
using testing::moved;

std::vector<long long> numbers(const char* text) {
  std::istringstream in(text ? text : "");
  std::vector<long long> v;
  long long x;
  while (in >> x) v.push_back(x);
  return v;
}

std::string trimmed(const char* text) {
  std::string s = text ? text : "";
  const auto b = s.find_first_not_of(" \n\t"), e = s.find_last_not_of(" \n\t");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

// Reads the slab a HyperSlab DataItem (start/stride/count, then an HDF
// reference "file:/dataset") selects, as doubles, checking the declared
// dataset dimensions against the file.
std::vector<double> read_reference(const fs::path& dir, vtkXMLDataElement* item) {
  vtkXMLDataElement* select = item;
  vtkXMLDataElement* source = item;
  const bool slab =
      item->GetAttribute("ItemType") && std::string(item->GetAttribute("ItemType")) == "HyperSlab";
  if (slab) {
    select = item->GetNestedElement(0);
    source = item->GetNestedElement(1);
  }
  const std::string ref = trimmed(source->GetCharacterData());
  const auto colon = ref.find(':');
  EXPECT_NE(colon, std::string::npos) << ref;
  const fs::path file = dir / ref.substr(0, colon);
  const std::string dataset = ref.substr(colon + 1);
  const auto declared = numbers(source->GetAttribute("Dimensions"));

  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(f, 0) << file;
  const hid_t d = H5Dopen2(f, dataset.c_str(), H5P_DEFAULT);
  EXPECT_GE(d, 0) << dataset;
  const hid_t space = H5Dget_space(d);
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> dims(rank);
  H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  EXPECT_EQ(declared.size(), dims.size()) << dataset;
  for (std::size_t a = 0; a < std::min(declared.size(), dims.size()); ++a) {
    EXPECT_EQ(static_cast<hsize_t>(declared[a]), dims[a]) << dataset << " dimension " << a;
  }
  hsize_t total = 1;
  if (slab) {
    const auto v = numbers(select->GetCharacterData());  // start, stride, count rows
    EXPECT_EQ(v.size(), 3u * rank);
    std::vector<hsize_t> start(rank), stride(rank), count(rank);
    for (int a = 0; a < rank; ++a) {
      start[a] = v[a];
      stride[a] = v[rank + a];
      count[a] = v[2 * rank + a];
      total *= count[a];
    }
    H5Sselect_hyperslab(space, H5S_SELECT_SET, start.data(), stride.data(), count.data(), nullptr);
  } else {
    for (hsize_t n : dims) total *= n;
  }
  std::vector<double> values(total);
  const hid_t memory = H5Screate_simple(1, &total, nullptr);
  // Species is an HDF5 enum: read it through its integer base type.
  const hid_t file_type = H5Dget_type(d);
  if (H5Tget_class(file_type) == H5T_ENUM) {
    std::vector<int> ints(total);
    EXPECT_GE(H5Dread(d, H5T_NATIVE_INT, memory, space, H5P_DEFAULT, ints.data()), 0);
    values.assign(ints.begin(), ints.end());
  } else {
    EXPECT_GE(H5Dread(d, H5T_NATIVE_DOUBLE, memory, space, H5P_DEFAULT, values.data()), 0);
  }
  H5Tclose(file_type);
  H5Sclose(memory);
  H5Sclose(space);
  H5Dclose(d);
  H5Fclose(f);
  return values;
}

TEST(WriteXdmf, EveryGridReferencesItsFramesData) {
  const fs::path dir = fs::temp_directory_path() / ("powderflow_xdmf_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const io::Frame first = make_frame({{0.5, 0.25, 1.0, 0.5, io::kBulk},
                                      {1.5, 0.75, 2.0, 0.05, io::kLubricant},
                                      {2.5, 1.25, 0.2, 0.5, io::kBed}},
                                     1.0);
  testing::write_trajectory(dir / "traj.h5",
                            {first, moved(first, 0.1, 0.2, 2.0), moved(first, 0.3, 0.4, 3.5)});
  const io::H5mdReader reader((dir / "traj.h5").string());
  write_xdmf(xdmf_layout(reader, "traj.h5"), dir / "traj.xmf");

  vtkNew<vtkXMLDataParser> parser;
  parser->SetFileName((dir / "traj.xmf").c_str());
  ASSERT_EQ(parser->Parse(), 1);
  vtkXMLDataElement* root = parser->GetRootElement();
  EXPECT_STREQ(root->GetName(), "Xdmf");
  vtkXMLDataElement* series = root->FindNestedElementWithName("Domain")->FindNestedElementWithName("Grid");
  ASSERT_NE(series, nullptr);
  EXPECT_STREQ(series->GetAttribute("CollectionType"), "Temporal");
  ASSERT_EQ(series->GetNumberOfNestedElements(), 3);
  for (int k = 0; k < 3; ++k) {
    vtkXMLDataElement* grid = series->GetNestedElement(k);
    double t = -1;
    grid->FindNestedElementWithName("Time")->GetScalarAttribute("Value", t);
    EXPECT_EQ(t, reader.times()[k]);
    vtkXMLDataElement* topology = grid->FindNestedElementWithName("Topology");
    EXPECT_STREQ(topology->GetAttribute("TopologyType"), "Polyvertex");
    EXPECT_STREQ(topology->GetAttribute("NumberOfElements"), "3");

    const io::Frame frame = reader.read_frame(k);
    const auto& p = frame.particles;
    const auto xyz = read_reference(dir, grid->FindNestedElementWithName("Geometry")->GetNestedElement(0));
    ASSERT_EQ(xyz.size(), 9u);
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_EQ(xyz[3 * i], p.x[i]);
      EXPECT_EQ(xyz[3 * i + 1], p.y[i]);
      EXPECT_EQ(xyz[3 * i + 2], p.z[i]);
    }
    int seen = 0;
    for (int a = 0; a < grid->GetNumberOfNestedElements(); ++a) {
      vtkXMLDataElement* attribute = grid->GetNestedElement(a);
      if (std::string(attribute->GetName()) != "Attribute") continue;
      const std::string name = attribute->GetAttribute("Name");
      const auto v = read_reference(dir, attribute->GetNestedElement(0));
      ++seen;
      if (name == "velocity") {
        ASSERT_EQ(v.size(), 9u);
        EXPECT_EQ(v[3], p.vx[1]);
        EXPECT_EQ(v[5], p.vz[1]);
      } else if (name == "angular_velocity") {
        EXPECT_EQ(v[8], p.wz[2]);
      } else if (name == "species") {
        EXPECT_EQ(v, (std::vector<double>{io::kBulk, io::kLubricant, io::kBed}));
      } else if (name == "radius") {
        EXPECT_EQ(v[1], p.radius[1]);
      } else if (name == "id") {
        EXPECT_EQ(v[2], static_cast<double>(p.id[2]));
      } else if (name == "mass") {
        EXPECT_EQ(v[0], p.mass[0]);
      } else {
        ADD_FAILURE() << "unexpected attribute " << name;
      }
    }
    EXPECT_EQ(seen, 6);
  }
  fs::remove_all(dir);
}

TEST(WriteXdmf, RejectsLayoutWithoutPosition) {
  XdmfLayout layout;
  layout.h5_file = "x.h5";
  layout.fields = {{"velocity", "/v", 3, false, 8, true}};
  EXPECT_THROW(write_xdmf(layout, fs::temp_directory_path() / "never.xmf"), std::runtime_error);
}

}  // namespace
}  // namespace powderflow::viz
