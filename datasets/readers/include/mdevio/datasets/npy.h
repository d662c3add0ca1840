// NumPy .npy files (format versions 1.0-3.0): the header parsed strictly, the data kept as bytes.
// Only what the datasets use is supported: little-endian float16/32/64 and int64, C order.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace mdevio::datasets {

enum class NpyDtype { kFloat16, kFloat32, kFloat64, kInt64 };

struct NpyArray {
  NpyDtype dtype = NpyDtype::kFloat32;
  std::vector<std::size_t> shape;  // C order
  std::vector<unsigned char> data;  // little-endian element bytes, row-major

  std::size_t size() const;        // number of elements
  static std::size_t ItemSize(NpyDtype dtype);
};

// Throws DatasetError (naming the file and the header field) for: a bad magic string, an
// unsupported version, a dtype other than '<f2' '<f4' '<f8' '<i8' (big-endian, other kinds and
// object arrays included), fortran_order True, a malformed shape, or truncated data.
NpyArray ReadNpy(const std::string& path);

// Every element converted to double, in C order.
std::vector<double> NpyToDoubles(const NpyArray& array);

// Writes a version 1.0 file with a 64-byte aligned header, as numpy does.
void WriteNpy(const std::string& path, const NpyArray& array);

}  // namespace mdevio::datasets
