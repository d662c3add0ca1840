#include "mdevio/datasets/hdf5_file.h"

#include <algorithm>
#include <filesystem>

#include <hdf5.h>

#include "mdevio/datasets/dataset_error.h"

namespace mdevio::datasets {
namespace {

static_assert(sizeof(hid_t) == sizeof(int64_t), "hid_t is stored as int64_t");

// Dataspace, datatype and property-list handles are closed with their own functions.
struct Space {
  hid_t id;
  explicit Space(hid_t i) : id(i) {}
  ~Space() { if (id >= 0) H5Sclose(id); }
};
struct Type {
  hid_t id;
  explicit Type(hid_t i) : id(i) {}
  ~Type() { if (id >= 0) H5Tclose(id); }
};
struct Plist {
  hid_t id;
  explicit Plist(hid_t i) : id(i) {}
  ~Plist() { if (id >= 0) H5Pclose(id); }
};
struct Dataset {
  hid_t id;
  explicit Dataset(hid_t i) : id(i) {}
  ~Dataset() { if (id >= 0) H5Dclose(id); }
};

// HDF5 prints its error stack to stderr by default; our errors say it better. The setting is
// per thread in HDF5's own state, restored at scope exit.
class QuietErrors {
 public:
  QuietErrors() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietErrors() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

}  // namespace

Hdf5File::Hdf5File(const std::string& path, Mode mode) : path_(path) {
  QuietErrors quiet;
  if (mode == Mode::kReadOnly) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec))
      throw DatasetError(path, 0, "", "file does not exist");
    if (H5Fis_hdf5(path.c_str()) <= 0) throw DatasetError(path, 0, "", "not an HDF5 file");
    file_ = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  } else {
    file_ = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  }
  if (file_ < 0) throw DatasetError(path, 0, "", "cannot open HDF5 file");
}

Hdf5File::~Hdf5File() {
  if (file_ >= 0) H5Fclose(file_);
}

bool Hdf5File::Exists(const std::string& name) const {
  QuietErrors quiet;
  if (name.empty() || name[0] != '/') return false;
  std::size_t pos = 1;
  while (true) {
    const std::size_t slash = name.find('/', pos);
    const std::string prefix = name.substr(0, slash);
    if (H5Lexists(file_, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    if (slash == std::string::npos) return true;
    pos = slash + 1;
  }
}

int64_t Hdf5File::OpenDataset(const std::string& dataset) const {
  if (!Exists(dataset)) throw DatasetError(path_, 0, dataset, "dataset does not exist");
  QuietErrors quiet;
  const hid_t id = H5Dopen2(file_, dataset.c_str(), H5P_DEFAULT);
  if (id < 0) throw DatasetError(path_, 0, dataset, "cannot open as a dataset");
  return id;
}

// Real M3ED files are LZF-compressed, a filter h5py bundles but libhdf5 does not: without the
// plugin every read fails, so say which filter is missing instead of "read failed".
void Hdf5File::CheckFilters(int64_t dataset_id, const std::string& dataset) const {
  Plist dcpl(H5Dget_create_plist(dataset_id));
  const int n = H5Pget_nfilters(dcpl.id);
  for (int i = 0; i < n; ++i) {
    unsigned flags = 0;
    size_t n_values = 0;
    char name[64] = {0};
    unsigned config = 0;
    const H5Z_filter_t id = H5Pget_filter2(dcpl.id, static_cast<unsigned>(i), &flags, &n_values,
                                           nullptr, sizeof(name), name, &config);
    if (id < 0 || (flags & H5Z_FLAG_OPTIONAL)) continue;
    if (H5Zfilter_avail(id) <= 0) {
      std::string hint;
      if (id == 32000)
        hint = " (LZF, used by M3ED: on Debian `apt-get install hdf5-plugin-lzf`, or set "
               "HDF5_PLUGIN_PATH to a folder holding the LZF plugin)";
      throw DatasetError(path_, 0, dataset,
                         "compressed with HDF5 filter " + std::to_string(id) + " '" + name +
                             "', which is not available" + hint);
    }
  }
}

std::vector<std::size_t> Hdf5File::Shape(const std::string& dataset) const {
  Dataset d(OpenDataset(dataset));
  Space s(H5Dget_space(d.id));
  const int nd = H5Sget_simple_extent_ndims(s.id);
  if (nd < 0) throw DatasetError(path_, 0, dataset, "cannot read the shape");
  std::vector<hsize_t> dims(static_cast<std::size_t>(nd));
  H5Sget_simple_extent_dims(s.id, dims.data(), nullptr);
  return std::vector<std::size_t>(dims.begin(), dims.end());
}

bool Hdf5File::IsInteger(const std::string& dataset) const {
  Dataset d(OpenDataset(dataset));
  Type t(H5Dget_type(d.id));
  return H5Tget_class(t.id) == H5T_INTEGER;
}

bool Hdf5File::IsFloat(const std::string& dataset) const {
  Dataset d(OpenDataset(dataset));
  Type t(H5Dget_type(d.id));
  return H5Tget_class(t.id) == H5T_FLOAT;
}

std::vector<double> Hdf5File::ReadDoubles(const std::string& dataset) const {
  Dataset d(OpenDataset(dataset));
  CheckFilters(d.id, dataset);
  Type t(H5Dget_type(d.id));
  const H5T_class_t c = H5Tget_class(t.id);
  if (c != H5T_INTEGER && c != H5T_FLOAT)
    throw DatasetError(path_, 0, dataset, "expected a numeric dataset");
  Space s(H5Dget_space(d.id));
  std::vector<double> out(static_cast<std::size_t>(H5Sget_simple_extent_npoints(s.id)));
  QuietErrors quiet;
  if (!out.empty() &&
      H5Dread(d.id, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    throw DatasetError(path_, 0, dataset, "read failed");
  return out;
}

std::vector<int64_t> Hdf5File::ReadInt64(const std::string& dataset) const {
  Dataset d(OpenDataset(dataset));
  CheckFilters(d.id, dataset);
  Type t(H5Dget_type(d.id));
  if (H5Tget_class(t.id) != H5T_INTEGER)
    throw DatasetError(path_, 0, dataset, "expected an integer dataset");
  Space s(H5Dget_space(d.id));
  std::vector<int64_t> out(static_cast<std::size_t>(H5Sget_simple_extent_npoints(s.id)));
  QuietErrors quiet;
  if (!out.empty() &&
      H5Dread(d.id, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    throw DatasetError(path_, 0, dataset, "read failed");
  return out;
}

std::string Hdf5File::ReadString(const std::string& dataset) const {
  Dataset d(OpenDataset(dataset));
  Type t(H5Dget_type(d.id));
  if (H5Tget_class(t.id) != H5T_STRING)
    throw DatasetError(path_, 0, dataset, "expected a string dataset");
  Space s(H5Dget_space(d.id));
  if (H5Sget_simple_extent_npoints(s.id) != 1)
    throw DatasetError(path_, 0, dataset, "expected a single string");
  QuietErrors quiet;
  if (H5Tis_variable_str(t.id) > 0) {
    Type mem(H5Tcopy(H5T_C_S1));
    H5Tset_size(mem.id, H5T_VARIABLE);
    H5Tset_cset(mem.id, H5Tget_cset(t.id));
    char* value = nullptr;
    if (H5Dread(d.id, mem.id, H5S_ALL, H5S_ALL, H5P_DEFAULT, &value) < 0)
      throw DatasetError(path_, 0, dataset, "read failed");
    std::string out = value ? value : "";
    H5Dvlen_reclaim(mem.id, s.id, H5P_DEFAULT, &value);
    return out;
  }
  const std::size_t size = H5Tget_size(t.id);
  std::string buf(size, '\0');
  Type mem(H5Tcopy(H5T_C_S1));
  H5Tset_size(mem.id, size);
  if (H5Dread(d.id, mem.id, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0)
    throw DatasetError(path_, 0, dataset, "read failed");
  buf.resize(buf.find('\0') == std::string::npos ? buf.size() : buf.find('\0'));
  return buf;
}

std::vector<uint8_t> Hdf5File::ReadUint8Slice(const std::string& dataset,
                                              std::size_t index) const {
  Dataset d(OpenDataset(dataset));
  CheckFilters(d.id, dataset);
  Space file_space(H5Dget_space(d.id));
  const int nd = H5Sget_simple_extent_ndims(file_space.id);
  if (nd < 1) throw DatasetError(path_, 0, dataset, "expected an array");
  std::vector<hsize_t> dims(static_cast<std::size_t>(nd));
  H5Sget_simple_extent_dims(file_space.id, dims.data(), nullptr);
  if (index >= dims[0])
    throw DatasetError(path_, 0, dataset,
                       "index " + std::to_string(index) + " out of range (" +
                           std::to_string(dims[0]) + ")");
  std::vector<hsize_t> start(dims.size(), 0), count = dims;
  start[0] = index;
  count[0] = 1;
  QuietErrors quiet;
  H5Sselect_hyperslab(file_space.id, H5S_SELECT_SET, start.data(), nullptr, count.data(),
                      nullptr);
  Space mem_space(H5Screate_simple(nd, count.data(), nullptr));
  std::size_t n = 1;
  for (std::size_t i = 1; i < dims.size(); ++i) n *= dims[i];
  std::vector<uint8_t> out(n);
  if (H5Dread(d.id, H5T_NATIVE_UINT8, mem_space.id, file_space.id, H5P_DEFAULT, out.data()) < 0)
    throw DatasetError(path_, 0, dataset, "read failed");
  return out;
}

void Hdf5File::Write(const std::string& dataset, const std::vector<std::size_t>& shape,
                     int64_t type, const void* data, std::size_t chunk_first_dim) {
  const std::vector<hsize_t> dims(shape.begin(), shape.end());
  Space space(dims.empty() ? H5Screate(H5S_SCALAR)
                           : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr));
  Plist lcpl(H5Pcreate(H5P_LINK_CREATE));
  H5Pset_create_intermediate_group(lcpl.id, 1);
  Plist dcpl(H5Pcreate(H5P_DATASET_CREATE));
  if (chunk_first_dim > 0 && !dims.empty()) {
    std::vector<hsize_t> chunk = dims;
    chunk[0] = std::min<hsize_t>(chunk_first_dim, dims[0]);
    H5Pset_chunk(dcpl.id, static_cast<int>(chunk.size()), chunk.data());
    H5Pset_deflate(dcpl.id, 1);
  }
  QuietErrors quiet;
  Dataset d(H5Dcreate2(file_, dataset.c_str(), type, space.id, lcpl.id, dcpl.id, H5P_DEFAULT));
  if (d.id < 0) throw DatasetError(path_, 0, dataset, "cannot create dataset");
  if (H5Dwrite(d.id, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    throw DatasetError(path_, 0, dataset, "write failed");
}

void Hdf5File::WriteDoubles(const std::string& dataset, const std::vector<std::size_t>& shape,
                            const std::vector<double>& data) {
  Write(dataset, shape, H5T_NATIVE_DOUBLE, data.data(), 0);
}

void Hdf5File::WriteInt64(const std::string& dataset, const std::vector<std::size_t>& shape,
                          const std::vector<int64_t>& data) {
  Write(dataset, shape, H5T_NATIVE_INT64, data.data(), 0);
}

void Hdf5File::WriteUint8(const std::string& dataset, const std::vector<std::size_t>& shape,
                          const std::vector<uint8_t>& data, std::size_t chunk_first_dim) {
  Write(dataset, shape, H5T_NATIVE_UINT8, data.data(), chunk_first_dim);
}

void Hdf5File::WriteString(const std::string& dataset, const std::string& value) {
  // Variable-length UTF-8, as h5py stores a Python str.
  Type t(H5Tcopy(H5T_C_S1));
  H5Tset_size(t.id, H5T_VARIABLE);
  H5Tset_cset(t.id, H5T_CSET_UTF8);
  const char* p = value.c_str();
  Write(dataset, {}, t.id, &p, 0);
}

}  // namespace mdevio::datasets
