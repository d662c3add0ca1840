// The one exception type of the dataset readers and writers. Every message names the file, and
// the line and field when there is one, so that a user can fix the input without a debugger.
#pragma once

#include <stdexcept>
#include <string>

namespace mdevio::datasets {

class DatasetError : public std::runtime_error {
 public:
  // line <= 0 means "the file as a whole"; an empty field means "no particular field".
  DatasetError(const std::string& file, int line, const std::string& field,
               const std::string& problem);

  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& field() const { return field_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string file_;
  int line_;
  std::string field_;
  std::string problem_;
};

}  // namespace mdevio::datasets
