#include "mdevio/datasets/dataset_error.h"

namespace mdevio::datasets {
namespace {

// "file:line: field 'f': problem", the layout compilers use, so editors can jump to it.
std::string Compose(const std::string& file, int line, const std::string& field,
                    const std::string& problem) {
  std::string msg = file;
  if (line > 0) msg += ":" + std::to_string(line);
  msg += ": ";
  if (!field.empty()) msg += "field '" + field + "': ";
  msg += problem;
  return msg;
}

}  // namespace

DatasetError::DatasetError(const std::string& file, int line, const std::string& field,
                           const std::string& problem)
    : std::runtime_error(Compose(file, line, field, problem)),
      file_(file),
      line_(line),
      field_(field),
      problem_(problem) {}

}  // namespace mdevio::datasets
