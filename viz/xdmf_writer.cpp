#include "viz/xdmf_writer.h"

#include <algorithm>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace powderflow::viz {
namespace {

// DataItem selecting frame k's [particles][components] slab of a field.
std::string data_item(const XdmfLayout& layout, const XdmfField& f, std::size_t frame,
                      const std::string& indent) {
  const bool vector = f.components > 1;
  std::ostringstream slab_dims;  // dimensions of one frame's slab
  slab_dims << layout.num_particles;
  if (vector) slab_dims << ' ' << f.components;
  std::ostringstream s;
  const char* type = f.integer ? "Int" : "Float";
  const std::string source = layout.h5_file + ":" + f.dataset;
  if (!f.time_dependent) {
    s << indent << "<DataItem Dimensions=\"" << slab_dims.str() << "\" NumberType=\"" << type
      << "\" Precision=\"" << f.precision << "\" Format=\"HDF\">" << source << "</DataItem>\n";
    return s.str();
  }
  // XDMF 2 HyperSlab: rows start / stride / count, one column per dataset
  // dimension, C order.
  s << indent << "<DataItem ItemType=\"HyperSlab\" Dimensions=\"" << slab_dims.str()
    << "\" Type=\"HyperSlab\">\n";
  s << indent << "  <DataItem Dimensions=\"3 " << (vector ? 3 : 2) << "\" Format=\"XML\">";
  s << frame << " 0" << (vector ? " 0" : "") << " 1 1" << (vector ? " 1" : "") << " 1 " << slab_dims.str()
    << "</DataItem>\n";
  s << indent << "  <DataItem Dimensions=\"" << layout.times.size() << " " << slab_dims.str()
    << "\" NumberType=\"" << type << "\" Precision=\"" << f.precision << "\" Format=\"HDF\">" << source
    << "</DataItem>\n";
  s << indent << "</DataItem>\n";
  return s.str();
}

}  // namespace

void write_xdmf(const XdmfLayout& layout, const std::filesystem::path& path) {
  const auto position = std::find_if(layout.fields.begin(), layout.fields.end(),
                                     [](const XdmfField& f) { return f.name == "position"; });
  if (position == layout.fields.end() || position->components != 3) {
    throw std::runtime_error("XDMF layout for " + layout.h5_file + " needs a 3-component 'position' field");
  }
  for (const auto& f : layout.fields) {
    if (f.components != 1 && f.components != 3) {
      throw std::runtime_error("XDMF field '" + f.name + "': expected 1 or 3 components, got " +
                               std::to_string(f.components));
    }
  }
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path.string());
  out << std::setprecision(17);
  out << "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n<Xdmf Version=\"2.0\">\n"
         "  <Domain>\n"
         "    <Grid Name=\"trajectory\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t k = 0; k < layout.times.size(); ++k) {
    out << "      <Grid Name=\"frame_" << k << "\" GridType=\"Uniform\">\n"
        << "        <Time Value=\"" << layout.times[k] << "\"/>\n"
        << "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << layout.num_particles
        << "\" NodesPerElement=\"1\"/>\n"
        << "        <Geometry GeometryType=\"XYZ\">\n"
        << data_item(layout, *position, k, "          ") << "        </Geometry>\n";
    for (const auto& f : layout.fields) {
      if (&f == &*position) continue;
      out << "        <Attribute Name=\"" << f.name << "\" AttributeType=\""
          << (f.components == 3 ? "Vector" : "Scalar") << "\" Center=\"Node\">\n"
          << data_item(layout, f, k, "          ") << "        </Attribute>\n";
    }
    out << "      </Grid>\n";
  }
  out << "    </Grid>\n  </Domain>\n</Xdmf>\n";
  if (!out) throw std::runtime_error("error writing " + path.string());
}

XdmfLayout xdmf_layout(const io::H5mdReader& reader, const std::string& h5_file) {
  XdmfLayout layout;
  layout.h5_file = h5_file;
  layout.num_particles = static_cast<std::int64_t>(reader.num_particles());
  layout.times = reader.times();
  const int precision = reader.precision() == io::Precision::kFloat32 ? 4 : 8;
  layout.fields.push_back({"position", "/particles/all/position/value", 3, false, precision, true});
  layout.fields.push_back({"velocity", "/particles/all/velocity/value", 3, false, precision, true});
  if (reader.has_angular_velocity()) {
    layout.fields.push_back(
        {"angular_velocity", "/particles/all/angular_velocity/value", 3, false, precision, true});
  }
  layout.fields.push_back({"id", "/particles/all/id", 1, true, 8, false});
  layout.fields.push_back({"species", "/particles/all/species", 1, true, 4, false});
  layout.fields.push_back({"radius", "/particles/all/radius", 1, false, 8, false});
  layout.fields.push_back({"mass", "/particles/all/mass", 1, false, 8, false});
  return layout;
}

}  // namespace powderflow::viz
