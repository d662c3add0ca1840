// A small RAII wrapper over the HDF5 C API: what the M3ED reader needs (shapes, numeric arrays,
// strings, one slice of an image stack) and what tests need to write M3ED-like fixtures.
// hdf5.h stays out of this header. Errors are DatasetError naming the file and the dataset.
//
// Thread safety: Debian's libhdf5 is built without its thread-safe option; use HDF5 from one
// thread at a time.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace mdevio::datasets {

class Hdf5File {
 public:
  enum class Mode { kReadOnly, kCreate };  // kCreate truncates an existing file
  Hdf5File(const std::string& path, Mode mode);
  ~Hdf5File();
  Hdf5File(const Hdf5File&) = delete;
  Hdf5File& operator=(const Hdf5File&) = delete;

  const std::string& path() const { return path_; }

  // True if every group along `name` ("/ovc/left/data") exists and the last link exists.
  bool Exists(const std::string& name) const;
  std::vector<std::size_t> Shape(const std::string& dataset) const;
  bool IsInteger(const std::string& dataset) const;
  bool IsFloat(const std::string& dataset) const;

  // Whole datasets converted by HDF5 to the requested type, in C order.
  std::vector<double> ReadDoubles(const std::string& dataset) const;
  std::vector<int64_t> ReadInt64(const std::string& dataset) const;
  // A scalar string dataset (fixed or variable length), or a 1-element array of one.
  std::string ReadString(const std::string& dataset) const;
  // Slice `index` along the first dimension of a uint8 dataset (one image of a stack).
  std::vector<uint8_t> ReadUint8Slice(const std::string& dataset, std::size_t index) const;

  // Writers for fixtures; intermediate groups are created. `chunk_first_dim` > 0 makes the
  // dataset chunked with that many rows per chunk (as M3ED's are), 0 contiguous.
  void WriteDoubles(const std::string& dataset, const std::vector<std::size_t>& shape,
                    const std::vector<double>& data);
  void WriteInt64(const std::string& dataset, const std::vector<std::size_t>& shape,
                  const std::vector<int64_t>& data);
  void WriteUint8(const std::string& dataset, const std::vector<std::size_t>& shape,
                  const std::vector<uint8_t>& data, std::size_t chunk_first_dim = 0);
  void WriteString(const std::string& dataset, const std::string& value);

 private:
  int64_t OpenDataset(const std::string& dataset) const;  // hid_t; caller closes
  void CheckFilters(int64_t dataset_id, const std::string& dataset) const;
  void Write(const std::string& dataset, const std::vector<std::size_t>& shape, int64_t type,
             const void* data, std::size_t chunk_first_dim);

  std::string path_;
  int64_t file_ = -1;  // hid_t
};

}  // namespace mdevio::datasets
