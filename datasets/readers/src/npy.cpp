#include "mdevio/datasets/npy.h"

#include <algorithm>
#include <charconv>
#include <cstring>
#include <fstream>
#include <limits>

#include <opencv2/core.hpp>

#include "mdevio/datasets/dataset_error.h"

namespace mdevio::datasets {
namespace {

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "the .npy and float-bytes PNG readers assume a little-endian host"
#endif

const char kMagic[] = "\x93NUMPY";

std::string DescrOf(NpyDtype dtype) {
  switch (dtype) {
    case NpyDtype::kFloat16: return "<f2";
    case NpyDtype::kFloat32: return "<f4";
    case NpyDtype::kFloat64: return "<f8";
    case NpyDtype::kInt64: return "<i8";
  }
  return "?";
}

// The value text after "'key':" in the header dict, up to the next top-level ',' or '}'.
std::string DictValue(const std::string& header, const std::string& key, const std::string& path) {
  const std::string k1 = "'" + key + "'";
  std::size_t pos = header.find(k1);
  if (pos == std::string::npos) pos = header.find("\"" + key + "\"");
  if (pos == std::string::npos) throw DatasetError(path, 0, key, "missing in the .npy header");
  pos = header.find(':', pos);
  if (pos == std::string::npos) throw DatasetError(path, 0, key, "malformed .npy header");
  ++pos;
  int depth = 0;
  std::size_t end = pos;
  for (; end < header.size(); ++end) {
    const char c = header[end];
    if (c == '(' || c == '[') ++depth;
    if (c == ')' || c == ']') --depth;
    if (depth == 0 && (c == ',' || c == '}')) break;
  }
  std::string v = header.substr(pos, end - pos);
  const std::size_t b = v.find_first_not_of(" \t");
  const std::size_t e = v.find_last_not_of(" \t");
  return b == std::string::npos ? std::string() : v.substr(b, e - b + 1);
}

}  // namespace

std::size_t NpyArray::ItemSize(NpyDtype dtype) {
  switch (dtype) {
    case NpyDtype::kFloat16: return 2;
    case NpyDtype::kFloat32: return 4;
    case NpyDtype::kFloat64: return 8;
    case NpyDtype::kInt64: return 8;
  }
  return 0;
}

std::size_t NpyArray::size() const {
  std::size_t n = 1;
  for (std::size_t s : shape) n *= s;
  return n;
}

NpyArray ReadNpy(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DatasetError(path, 0, "", "cannot open file");
  in.seekg(0, std::ios::end);
  const std::streamoff file_size = in.tellg();
  in.seekg(0, std::ios::beg);
  std::vector<unsigned char> bytes(static_cast<std::size_t>(std::max<std::streamoff>(file_size, 0)));
  if (!in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size())))
    throw DatasetError(path, 0, "", "read error");
  if (bytes.size() < 10 || std::memcmp(bytes.data(), kMagic, 6) != 0)
    throw DatasetError(path, 0, "magic", "not a .npy file (no \\x93NUMPY magic)");
  const int major = bytes[6];
  std::size_t header_len = 0;
  std::size_t offset = 0;
  if (major == 1) {
    header_len = bytes[8] | (std::size_t(bytes[9]) << 8);
    offset = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) throw DatasetError(path, 0, "header", "truncated .npy header");
    header_len = bytes[8] | (std::size_t(bytes[9]) << 8) | (std::size_t(bytes[10]) << 16) |
                 (std::size_t(bytes[11]) << 24);
    offset = 12;
  } else {
    throw DatasetError(path, 0, "version",
                       "unsupported .npy format version " + std::to_string(major));
  }
  if (offset + header_len > bytes.size())
    throw DatasetError(path, 0, "header", "truncated .npy header");
  const std::string header(bytes.begin() + offset, bytes.begin() + offset + header_len);

  NpyArray array;
  std::string descr = DictValue(header, "descr", path);
  if (descr.size() >= 2 && (descr.front() == '\'' || descr.front() == '"'))
    descr = descr.substr(1, descr.size() - 2);
  if (descr == "<f2") {
    array.dtype = NpyDtype::kFloat16;
  } else if (descr == "<f4") {
    array.dtype = NpyDtype::kFloat32;
  } else if (descr == "<f8") {
    array.dtype = NpyDtype::kFloat64;
  } else if (descr == "<i8") {
    array.dtype = NpyDtype::kInt64;
  } else {
    throw DatasetError(path, 0, "descr",
                       "unsupported dtype '" + descr +
                           "' (supported: little-endian '<f2', '<f4', '<f8', '<i8')");
  }
  const std::string fortran = DictValue(header, "fortran_order", path);
  if (fortran == "True")
    throw DatasetError(path, 0, "fortran_order",
                       "Fortran-order arrays are not supported; save with C order");
  if (fortran != "False")
    throw DatasetError(path, 0, "fortran_order", "expected True or False, got '" + fortran + "'");
  const std::string shape = DictValue(header, "shape", path);
  if (shape.size() < 2 || shape.front() != '(' || shape.back() != ')')
    throw DatasetError(path, 0, "shape", "expected a tuple, got '" + shape + "'");
  std::string inner = shape.substr(1, shape.size() - 2);
  std::size_t start = 0;
  while (start < inner.size()) {
    std::size_t comma = inner.find(',', start);
    if (comma == std::string::npos) comma = inner.size();
    std::string item = inner.substr(start, comma - start);
    const std::size_t b = item.find_first_not_of(" \t");
    if (b != std::string::npos) {
      item = item.substr(b, item.find_last_not_of(" \t") - b + 1);
      if (item.empty() || item.find_first_not_of("0123456789") != std::string::npos)
        throw DatasetError(path, 0, "shape", "malformed dimension '" + item + "' in " + shape);
      std::size_t dim = 0;
      const auto [end, ec] = std::from_chars(item.data(), item.data() + item.size(), dim);
      if (ec != std::errc() || end != item.data() + item.size())
        throw DatasetError(path, 0, "shape", "dimension '" + item + "' out of range in " + shape);
      array.shape.push_back(dim);
    }
    start = comma + 1;
  }
  // Element and byte counts that do not fit in size_t would wrap and pass the size check below
  // with a shape the data does not have.
  const std::size_t max = std::numeric_limits<std::size_t>::max();
  std::size_t n_bytes = NpyArray::ItemSize(array.dtype);
  if (std::find(array.shape.begin(), array.shape.end(), 0) != array.shape.end()) n_bytes = 0;
  for (std::size_t d : array.shape) {
    if (n_bytes != 0 && d > max / n_bytes)
      throw DatasetError(path, 0, "shape", "shape " + shape + " is too large");
    n_bytes *= d;
  }
  const std::size_t data_offset = offset + header_len;
  if (bytes.size() - data_offset < n_bytes)
    throw DatasetError(path, 0, "data",
                       "truncated: shape " + shape + " needs " + std::to_string(n_bytes) +
                           " bytes, file has " + std::to_string(bytes.size() - data_offset));
  array.data.assign(bytes.begin() + data_offset, bytes.begin() + data_offset + n_bytes);
  return array;
}

std::vector<double> NpyToDoubles(const NpyArray& a) {
  const std::size_t n = a.size();
  std::vector<double> out(n);
  const unsigned char* p = a.data.data();
  for (std::size_t i = 0; i < n; ++i) {
    switch (a.dtype) {
      case NpyDtype::kFloat16: {
        cv::float16_t h;
        uint16_t bits;
        std::memcpy(&bits, p + 2 * i, 2);
        h = cv::float16_t::fromBits(bits);
        out[i] = static_cast<float>(h);
        break;
      }
      case NpyDtype::kFloat32: {
        float f;
        std::memcpy(&f, p + 4 * i, 4);
        out[i] = f;
        break;
      }
      case NpyDtype::kFloat64: std::memcpy(&out[i], p + 8 * i, 8); break;
      case NpyDtype::kInt64: {
        int64_t v;
        std::memcpy(&v, p + 8 * i, 8);
        out[i] = static_cast<double>(v);
        break;
      }
    }
  }
  return out;
}

void WriteNpy(const std::string& path, const NpyArray& array) {
  if (array.data.size() != array.size() * NpyArray::ItemSize(array.dtype))
    throw DatasetError(path, 0, "data", "byte count does not match shape and dtype");
  std::string shape = "(";
  for (std::size_t i = 0; i < array.shape.size(); ++i) {
    if (i > 0) shape += ", ";
    shape += std::to_string(array.shape[i]);
  }
  if (array.shape.size() == 1) shape += ",";  // Python's one-element tuple
  shape += ")";
  std::string header = "{'descr': '" + DescrOf(array.dtype) +
                       "', 'fortran_order': False, 'shape': " + shape + ", }";
  const std::size_t unpadded = 10 + header.size() + 1;  // magic+version+len, dict, '\n'
  header.append((64 - unpadded % 64) % 64, ' ');
  header += '\n';
  std::ofstream out(path, std::ios::binary);
  if (!out) throw DatasetError(path, 0, "", "cannot create file");
  out.write(kMagic, 6);
  const unsigned char version[2] = {1, 0};
  out.write(reinterpret_cast<const char*>(version), 2);
  const unsigned char len[2] = {static_cast<unsigned char>(header.size() & 0xff),
                                static_cast<unsigned char>(header.size() >> 8)};
  out.write(reinterpret_cast<const char*>(len), 2);
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  out.write(reinterpret_cast<const char*>(array.data.data()),
            static_cast<std::streamsize>(array.data.size()));
  if (!out) throw DatasetError(path, 0, "", "write failed");
}

}  // namespace mdevio::datasets
