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
  const std::int64_t n = layout.num_particles;
  const std::string type = f.integer ? "Int" : "Float";
  const std::string slab_dims = std::to_string(n) + (f.components > 1 ? " " + std::to_string(f.components) : "");
  std::ostringstream s;
  const std::string source = layout.h5_file + ":" + f.dataset;
  if (!f.time_dependent) {
    s << indent << "<DataItem Dimensions=\"" << slab_dims << "\" NumberType=\"" << type
      << "\" Precision=\"" << f.precision << "\" Format=\"HDF\">" << source << "</DataItem>\n";
    return s.str();
  }
  const std::size_t num_frames = layout.times.size();
  const bool vector = f.components > 1;
  s << indent << "<DataItem ItemType=\"HyperSlab\" Dimensions=\"" << slab_dims
    << "\" Type=\"HyperSlab\">\n";
  // start / stride / count, one column per dataset dimension
  s << indent << "  <DataItem Dimensions=\"3 " << (vector ? 3 : 2) << "\" Format=\"XML\">" << frame
    << " 0" << (vector ? " 0" : "") << " 1 1" << (vector ? " 1" : "") << " 1 " << n
    << (vector ? " " + std::to_string(f.components) : "") << "</DataItem>\n";
  s << indent << "  <DataItem Dimensions=\"" << num_frames << " " << slab_dims << "\" NumberType=\""
    << type << "\" Precision=\"" << f.precision << "\" Format=\"HDF\">" << source << "</DataItem>\n";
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

}  // namespace powderflow::viz
