#include "io/hdf5_util.h"

#include <algorithm>
#include <mutex>

namespace powderflow::io::hdf5 {

void silence_errors() {
  static std::once_flag once;
  std::call_once(once, [] { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); });
}

std::string last_error() {
  std::string innermost;
  // Walking downward visits the API call first and the root cause last.
  auto visit = [](unsigned, const H5E_error2_t* e, void* data) -> herr_t {
    if (e->desc != nullptr && e->desc[0] != '\0') *static_cast<std::string*>(data) = e->desc;
    return 0;
  };
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, visit, &innermost);
  return innermost;
}

hid_t check(hid_t id, const std::string& what) {
  if (id < 0) {
    const std::string detail = last_error();
    throw std::runtime_error(detail.empty() ? what : what + " (HDF5: " + detail + ")");
  }
  return id;
}

bool exists(hid_t loc, const std::string& path) {
  // H5Lexists fails (rather than returning false) when a parent is missing.
  std::size_t pos = 0;
  while (pos != std::string::npos) {
    pos = path.find('/', pos + 1);
    const std::string prefix = path.substr(0, pos);
    if (prefix.empty() || prefix == "/") continue;
    if (H5Lexists(loc, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
  }
  return true;
}

Handle create_group(hid_t loc, const std::string& path) {
  Handle lcpl(check(H5Pcreate(H5P_LINK_CREATE), "link property list"), H5Pclose);
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  return Handle(check(H5Gcreate2(loc, path.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT),
                      "cannot create group " + path),
                H5Gclose);
}

Handle open_group(hid_t loc, const std::string& path) {
  return Handle(check(H5Gopen2(loc, path.c_str(), H5P_DEFAULT), "cannot open group " + path), H5Gclose);
}

Handle open_dataset(hid_t loc, const std::string& path) {
  return Handle(check(H5Dopen2(loc, path.c_str(), H5P_DEFAULT), "cannot open dataset " + path), H5Dclose);
}

bool has_attribute(hid_t obj, const std::string& name) { return H5Aexists(obj, name.c_str()) > 0; }

namespace {

Handle simple_space(const std::vector<hsize_t>& dims) {
  if (dims.empty()) return Handle(check(H5Screate(H5S_SCALAR), "dataspace"), H5Sclose);
  return Handle(check(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), "dataspace"),
                H5Sclose);
}

// Fixed-length, null-terminated string type wide enough for every entry.
Handle string_type(const std::vector<std::string>& v) {
  std::size_t width = 1;
  for (const auto& s : v) width = std::max(width, s.size() + 1);
  Handle t(check(H5Tcopy(H5T_C_S1), "string type"), H5Tclose);
  H5Tset_size(t.get(), width);
  H5Tset_strpad(t.get(), H5T_STR_NULLTERM);
  H5Tset_cset(t.get(), H5T_CSET_UTF8);
  return t;
}

std::vector<char> pack_strings(const std::vector<std::string>& v, std::size_t width) {
  std::vector<char> buf(std::max<std::size_t>(v.size(), 1) * width, '\0');
  for (std::size_t i = 0; i < v.size(); ++i) std::copy(v[i].begin(), v[i].end(), &buf[i * width]);
  return buf;
}

void write_numeric_attribute(hid_t obj, const std::string& name, hid_t file_type, hid_t mem_type,
                             const std::vector<hsize_t>& dims, const void* data) {
  Handle attr;
  if (has_attribute(obj, name)) {
    attr = Handle(check(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "open attribute " + name), H5Aclose);
  } else {
    Handle space = simple_space(dims);
    attr = Handle(check(H5Acreate2(obj, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                        "create attribute " + name),
                  H5Aclose);
  }
  check(H5Awrite(attr.get(), mem_type, data), "write attribute " + name);
}

void write_string_attribute(hid_t obj, const std::string& name, const std::vector<std::string>& v,
                            bool scalar) {
  if (has_attribute(obj, name)) check(H5Adelete(obj, name.c_str()), "replace attribute " + name);
  Handle type = string_type(v);
  Handle space = scalar ? simple_space({}) : simple_space({v.size()});
  Handle attr(check(H5Acreate2(obj, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
                    "create attribute " + name),
              H5Aclose);
  const auto buf = pack_strings(v, H5Tget_size(type.get()));
  check(H5Awrite(attr.get(), type.get(), buf.data()), "write attribute " + name);
}

hssize_t element_count(hid_t space) {
  return H5Sget_simple_extent_type(space) == H5S_SCALAR ? 1 : H5Sget_simple_extent_npoints(space);
}

// Reads fixed- or variable-length strings from an attribute or dataset.
template <typename Read>
std::vector<std::string> read_strings(hid_t file_type, hid_t space, Read read, const std::string& what) {
  if (H5Tget_class(file_type) != H5T_STRING) throw std::runtime_error(what + " is not text");
  const auto n = static_cast<std::size_t>(element_count(space));
  std::vector<std::string> out;
  if (H5Tis_variable_str(file_type) > 0) {
    Handle mem(check(H5Tcopy(H5T_C_S1), "string type"), H5Tclose);
    H5Tset_size(mem.get(), H5T_VARIABLE);
    std::vector<char*> ptrs(n, nullptr);
    check(read(mem.get(), ptrs.data()), "read " + what);
    for (char* p : ptrs) out.emplace_back(p != nullptr ? p : "");
    H5Dvlen_reclaim(mem.get(), space, H5P_DEFAULT, ptrs.data());
  } else {
    const std::size_t width = H5Tget_size(file_type);
    Handle mem(check(H5Tcopy(file_type), "string type"), H5Tclose);
    std::vector<char> buf(n * width + 1, '\0');
    check(read(mem.get(), buf.data()), "read " + what);
    for (std::size_t i = 0; i < n; ++i) {
      const char* s = &buf[i * width];
      out.emplace_back(s, std::find(s, s + width, '\0'));
    }
  }
  return out;
}

template <typename T>
std::vector<T> read_numeric_attribute(hid_t obj, const std::string& name, hid_t mem_type) {
  Handle attr(check(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "missing attribute " + name), H5Aclose);
  Handle space(check(H5Aget_space(attr.get()), "attribute space"), H5Sclose);
  Handle type(check(H5Aget_type(attr.get()), "attribute type"), H5Tclose);
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls != H5T_INTEGER && cls != H5T_FLOAT) {
    throw std::runtime_error("attribute " + name + " is not numeric");
  }
  std::vector<T> v(static_cast<std::size_t>(element_count(space.get())));
  check(H5Aread(attr.get(), mem_type, v.data()), "read attribute " + name);
  return v;
}

}  // namespace

void write_attribute(hid_t obj, const std::string& name, const std::vector<std::int32_t>& v) {
  write_numeric_attribute(obj, name, H5T_STD_I32LE, H5T_NATIVE_INT32, {v.size()}, v.data());
}
void write_attribute(hid_t obj, const std::string& name, std::int64_t v) {
  write_numeric_attribute(obj, name, H5T_STD_I64LE, H5T_NATIVE_INT64, {}, &v);
}
void write_attribute(hid_t obj, const std::string& name, double v) {
  write_numeric_attribute(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {}, &v);
}
void write_attribute(hid_t obj, const std::string& name, const std::vector<double>& v) {
  write_numeric_attribute(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {v.size()}, v.data());
}
void write_attribute(hid_t obj, const std::string& name, const std::string& v) {
  write_string_attribute(obj, name, {v}, true);
}
void write_attribute(hid_t obj, const std::string& name, const std::vector<std::string>& v) {
  write_string_attribute(obj, name, v, false);
}

std::vector<std::int64_t> read_int_attribute(hid_t obj, const std::string& name) {
  return read_numeric_attribute<std::int64_t>(obj, name, H5T_NATIVE_INT64);
}
std::vector<double> read_double_attribute(hid_t obj, const std::string& name) {
  return read_numeric_attribute<double>(obj, name, H5T_NATIVE_DOUBLE);
}
std::vector<std::string> read_string_attribute(hid_t obj, const std::string& name) {
  Handle attr(check(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "missing attribute " + name), H5Aclose);
  Handle space(check(H5Aget_space(attr.get()), "attribute space"), H5Sclose);
  Handle type(check(H5Aget_type(attr.get()), "attribute type"), H5Tclose);
  return read_strings(
      type.get(), space.get(), [&](hid_t mem, void* buf) { return H5Aread(attr.get(), mem, buf); },
      "attribute " + name);
}

void write_string_dataset(hid_t loc, const std::string& name, const std::string& text) {
  Handle type = string_type({text});
  Handle space = simple_space({});
  Handle ds(
      check(H5Dcreate2(loc, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
            "create dataset " + name),
      H5Dclose);
  const auto buf = pack_strings({text}, H5Tget_size(type.get()));
  check(H5Dwrite(ds.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()), "write dataset " + name);
}

void write_string_dataset(hid_t loc, const std::string& name, const std::vector<std::string>& lines) {
  Handle type = string_type(lines);
  Handle space = simple_space({lines.size()});
  Handle ds(
      check(H5Dcreate2(loc, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
            "create dataset " + name),
      H5Dclose);
  if (lines.empty()) return;
  const auto buf = pack_strings(lines, H5Tget_size(type.get()));
  check(H5Dwrite(ds.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()), "write dataset " + name);
}

std::vector<std::string> read_string_dataset(hid_t loc, const std::string& name) {
  Handle ds = open_dataset(loc, name);
  Handle space(check(H5Dget_space(ds.get()), "dataset space"), H5Sclose);
  Handle type(check(H5Dget_type(ds.get()), "dataset type"), H5Tclose);
  if (element_count(space.get()) == 0) return {};
  return read_strings(
      type.get(), space.get(),
      [&](hid_t mem, void* buf) { return H5Dread(ds.get(), mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf); },
      "dataset " + name);
}

template <typename T>
void write_vector(hid_t loc, const std::string& name, const std::vector<T>& v, hid_t file_type) {
  Handle space = simple_space({v.size()});
  Handle ds(
      check(H5Dcreate2(loc, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
            "create dataset " + name),
      H5Dclose);
  if (v.empty()) return;
  check(H5Dwrite(ds.get(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()),
        "write dataset " + name);
}

template <typename T>
std::vector<T> read_vector(hid_t dataset, hsize_t first, hsize_t count) {
  std::vector<T> v(count);
  read_rows(dataset, first, count, native_type<T>(), v.data());
  return v;
}

template void write_vector(hid_t, const std::string&, const std::vector<double>&, hid_t);
template void write_vector(hid_t, const std::string&, const std::vector<std::int64_t>&, hid_t);
template void write_vector(hid_t, const std::string&, const std::vector<std::int32_t>&, hid_t);
template std::vector<double> read_vector(hid_t, hsize_t, hsize_t);
template std::vector<float> read_vector(hid_t, hsize_t, hsize_t);
template std::vector<std::int64_t> read_vector(hid_t, hsize_t, hsize_t);
template std::vector<std::int32_t> read_vector(hid_t, hsize_t, hsize_t);
template std::vector<std::uint8_t> read_vector(hid_t, hsize_t, hsize_t);

Handle create_extendable(hid_t loc, const std::string& name, hid_t file_type, const std::vector<hsize_t>& row,
                         hsize_t chunk_rows, int deflate_level) {
  std::vector<hsize_t> dims{0}, max_dims{H5S_UNLIMITED}, chunk{std::max<hsize_t>(chunk_rows, 1)};
  for (hsize_t r : row) {
    dims.push_back(r);
    max_dims.push_back(r);
    chunk.push_back(std::max<hsize_t>(r, 1));
  }
  Handle space(
      check(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), max_dims.data()), "dataspace"),
      H5Sclose);
  Handle dcpl(check(H5Pcreate(H5P_DATASET_CREATE), "dataset property list"), H5Pclose);
  check(H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()), "chunk " + name);
  if (deflate_level > 0) {
    check(H5Pset_shuffle(dcpl.get()), "shuffle " + name);
    check(H5Pset_deflate(dcpl.get(), static_cast<unsigned>(deflate_level)), "deflate " + name);
  }
  return Handle(
      check(H5Dcreate2(loc, name.c_str(), file_type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
            "create dataset " + name),
      H5Dclose);
}

std::vector<hsize_t> extent(hid_t dataset) {
  Handle space(check(H5Dget_space(dataset), "dataset space"), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  std::vector<hsize_t> dims(static_cast<std::size_t>(std::max(rank, 0)));
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return dims;
}

void set_rows(hid_t dataset, hsize_t rows) {
  std::vector<hsize_t> dims = extent(dataset);
  dims.at(0) = rows;
  check(H5Dset_extent(dataset, dims.data()), "extend dataset");
}

namespace {

// Selects rows [first, first+count) of `dataset` and a matching memory space.
std::pair<Handle, Handle> row_selection(hid_t dataset, hsize_t first, hsize_t count) {
  Handle file_space(check(H5Dget_space(dataset), "dataset space"), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(file_space.get());
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(file_space.get(), dims.data(), nullptr);
  if (first + count > dims.at(0)) throw std::runtime_error("row range beyond the dataset");
  std::vector<hsize_t> start(dims.size(), 0), size = dims;
  start[0] = first;
  size[0] = count;
  check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr, size.data(), nullptr),
        "select rows");
  Handle mem_space(check(H5Screate_simple(rank, size.data(), nullptr), "memory space"), H5Sclose);
  return {std::move(file_space), std::move(mem_space)};
}

}  // namespace

void write_rows(hid_t dataset, hsize_t first, hsize_t count, hid_t mem_type, const void* data) {
  if (count == 0) return;
  auto [file_space, mem_space] = row_selection(dataset, first, count);
  check(H5Dwrite(dataset, mem_type, mem_space.get(), file_space.get(), H5P_DEFAULT, data), "write rows");
}

void read_rows(hid_t dataset, hsize_t first, hsize_t count, hid_t mem_type, void* data) {
  if (count == 0) return;
  auto [file_space, mem_space] = row_selection(dataset, first, count);
  check(H5Dread(dataset, mem_type, mem_space.get(), file_space.get(), H5P_DEFAULT, data), "read rows");
}

Box read_box(hid_t file) {
  Handle group = open_group(file, layout::kBox);
  Handle edges_ds = open_dataset(group.get(), "edges");
  Handle lower_ds = open_dataset(group.get(), "lower_corner");
  const auto edges = read_vector<double>(edges_ds.get(), 0, 3);
  const auto lower = read_vector<double>(lower_ds.get(), 0, 3);
  const auto boundary = read_string_attribute(group.get(), "boundary");
  if (boundary.size() != 3) throw std::runtime_error("box boundary is not 3 strings");
  Box box;
  for (int a = 0; a < 3; ++a) {
    box.lo[a] = lower[a];
    box.hi[a] = lower[a] + edges[a];
    box.periodic[a] = boundary[a] == "periodic";
  }
  return box;
}

}  // namespace powderflow::io::hdf5
