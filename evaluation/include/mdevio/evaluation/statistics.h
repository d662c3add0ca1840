#pragma once
// Summary statistics of a list of errors, with evo's definitions (std is the population one,
// median the mean of the two middle values for an even count).

#include <cstddef>
#include <vector>

namespace mdevio {
namespace evaluation {

struct ErrorStatistics {
  std::size_t count = 0;
  double rmse = 0.0;
  double mean = 0.0;
  double median = 0.0;
  double std = 0.0;
  double min = 0.0;
  double max = 0.0;
  double sse = 0.0;
};

// All zero for an empty list.
ErrorStatistics ComputeStatistics(const std::vector<double>& errors);

}  // namespace evaluation
}  // namespace mdevio
