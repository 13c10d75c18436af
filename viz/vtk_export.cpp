#include "viz/vtk_export.h"

#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDoubleArray.h>
#include <vtkFieldData.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkStringArray.h>
#include <vtkTypeInt64Array.h>
#include <vtkUnsignedCharArray.h>
#include <vtkXMLPolyDataWriter.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <stdexcept>
#include <unordered_map>

#include "viz/markup_escape.h"

namespace powderflow::viz {
namespace {

void write_polydata(vtkPolyData* poly, const std::filesystem::path& path) {
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  vtkNew<vtkXMLPolyDataWriter> writer;
  writer->SetFileName(path.c_str());
  writer->SetInputData(poly);
  writer->SetDataModeToBinary();
  writer->SetCompressorTypeToZLib();
  if (writer->Write() != 1) throw std::runtime_error("cannot write " + path.string());
}

vtkNew<vtkDoubleArray> vector_array(const char* name, const std::vector<double>& a,
                                    const std::vector<double>& b, const std::vector<double>& c) {
  vtkNew<vtkDoubleArray> array;
  array->SetName(name);
  array->SetNumberOfComponents(3);
  array->SetNumberOfTuples(static_cast<vtkIdType>(a.size()));
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double v[3] = {a[i], b[i], c[i]};
    array->SetTypedTuple(static_cast<vtkIdType>(i), v);
  }
  return array;
}

void add_frame_field_data(const io::Frame& frame, vtkPolyData* poly) {
  vtkNew<vtkDoubleArray> time;
  time->SetName("TimeValue");
  time->InsertNextValue(frame.time);
  poly->GetFieldData()->AddArray(time);
  vtkNew<vtkTypeInt64Array> step;
  step->SetName("step");
  step->InsertNextValue(frame.step);
  poly->GetFieldData()->AddArray(step);
  vtkNew<vtkStringArray> names;
  names->SetName("species_names");
  for (const auto& n : frame.species_names) names->InsertNextValue(n);
  poly->GetFieldData()->AddArray(names);
}


}  // namespace

void write_particles_vtp(const io::Frame& frame, const std::vector<PointScalar>& extra,
                         const std::filesystem::path& path) {
  const auto& p = frame.particles;
  const auto n = static_cast<vtkIdType>(p.size());
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(n);
  for (vtkIdType i = 0; i < n; ++i) points->SetPoint(i, p.x[i], p.y[i], p.z[i]);

  vtkNew<vtkCellArray> verts;
  verts->AllocateExact(n, n);
  for (vtkIdType i = 0; i < n; ++i) verts->InsertNextCell(1, &i);

  vtkNew<vtkPolyData> poly;
  poly->SetPoints(points);
  poly->SetVerts(verts);

  vtkNew<vtkTypeInt64Array> id;
  id->SetName("id");
  id->SetNumberOfTuples(n);
  vtkNew<vtkIntArray> species;
  species->SetName("species");
  species->SetNumberOfTuples(n);
  vtkNew<vtkDoubleArray> radius;
  radius->SetName("radius");
  radius->SetNumberOfTuples(n);
  for (vtkIdType i = 0; i < n; ++i) {
    id->SetValue(i, p.id[i]);
    species->SetValue(i, p.species[i]);
    radius->SetValue(i, p.radius[i]);
  }
  auto* pd = poly->GetPointData();
  pd->AddArray(id);
  pd->AddArray(species);
  pd->SetScalars(radius);  // ParaView's Point Gaussian / glyph scale picks the active scalars
  pd->AddArray(vector_array("velocity", p.vx, p.vy, p.vz));
  if (frame.has_angular_velocity) pd->AddArray(vector_array("angular_velocity", p.wx, p.wy, p.wz));
  for (const auto& s : extra) {
    if (s.values.size() != p.size()) {
      throw std::runtime_error("point array '" + s.name + "' has " + std::to_string(s.values.size()) +
                               " values for " + std::to_string(p.size()) + " particles");
    }
    vtkNew<vtkDoubleArray> a;
    a->SetName(s.name.c_str());
    a->SetNumberOfTuples(n);
    for (vtkIdType i = 0; i < n; ++i) a->SetValue(i, s.values[i]);
    pd->AddArray(a);
  }
  add_frame_field_data(frame, poly);
  write_polydata(poly, path);
}

void write_pvd(const std::vector<PvdEntry>& entries, const std::filesystem::path& path) {
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path.string());
  out << "<?xml version=\"1.0\"?>\n"
         "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
         "  <Collection>\n";
  out << std::setprecision(17);
  for (const auto& e : entries) {
    out << "    <DataSet timestep=\"" << e.time << "\" group=\"\" part=\"0\" file=\"" << escape_markup(e.file)
        << "\"/>\n";
  }
  out << "  </Collection>\n</VTKFile>\n";
  if (!out) throw std::runtime_error("error writing " + path.string());
}

void write_contacts_vtp(const io::Frame& frame, const std::vector<ContactPair>& contacts,
                        const std::filesystem::path& path) {
  const auto& p = frame.particles;
  std::unordered_map<std::int64_t, std::size_t> index;
  index.reserve(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) index.emplace(p.id[i], i);
  auto lookup = [&](std::int64_t id) {
    const auto it = index.find(id);
    if (it == index.end()) {
      throw std::runtime_error("contact names particle id " + std::to_string(id) +
                               ", which is not in the frame at step " + std::to_string(frame.step));
    }
    return it->second;
  };

  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  for (std::size_t i = 0; i < p.size(); ++i) points->InsertNextPoint(p.x[i], p.y[i], p.z[i]);
  vtkNew<vtkCellArray> lines;
  const int num_species = static_cast<int>(frame.species_names.size());
  vtkNew<vtkIntArray> pair_type;
  pair_type->SetName("pair_type");
  vtkNew<vtkUnsignedCharArray> periodic;
  periodic->SetName("periodic");
  vtkNew<vtkDoubleArray> gap;
  gap->SetName("gap");
  bool any_gap = false;

  for (const auto& c : contacts) {
    const std::size_t i = lookup(c.id_i);
    const std::size_t j = lookup(c.id_j);
    const double ri[3] = {p.x[i], p.y[i], p.z[i]};
    double rj[3] = {p.x[j], p.y[j], p.z[j]};
    bool wrapped = false;
    for (int a = 0; a < 3; ++a) {
      if (!frame.box.periodic[a]) continue;
      const double length = frame.box.length(a);
      const double shift = length * std::round((rj[a] - ri[a]) / length);
      if (shift != 0.0) {
        rj[a] -= shift;
        wrapped = true;
      }
    }
    vtkIdType end = static_cast<vtkIdType>(j);
    if (wrapped) end = points->InsertNextPoint(rj);
    const vtkIdType ends[2] = {static_cast<vtkIdType>(i), end};
    lines->InsertNextCell(2, ends);
    const int si = p.species[i];
    const int sj = p.species[j];
    pair_type->InsertNextValue(std::min(si, sj) * num_species + std::max(si, sj));
    periodic->InsertNextValue(wrapped ? 1 : 0);
    gap->InsertNextValue(c.gap);
    any_gap = any_gap || !std::isnan(c.gap);
  }

  vtkNew<vtkPolyData> poly;
  poly->SetPoints(points);
  poly->SetLines(lines);
  poly->GetCellData()->AddArray(pair_type);
  poly->GetCellData()->AddArray(periodic);
  if (any_gap) poly->GetCellData()->AddArray(gap);
  vtkNew<vtkStringArray> type_names;
  type_names->SetName("pair_type_names");
  for (int a = 0; a < num_species; ++a) {
    for (int b = 0; b < num_species; ++b) {
      type_names->InsertNextValue(frame.species_names[a] + "-" + frame.species_names[b]);
    }
  }
  poly->GetFieldData()->AddArray(type_names);
  add_frame_field_data(frame, poly);
  write_polydata(poly, path);
}

}  // namespace powderflow::viz
