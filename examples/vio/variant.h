// The paper's integration variants, on their own so that the per-variant programs
// (examples/variants/) compile without the configuration's headers.
#pragma once

namespace mdevio::vio {

// Each one switch (docs/depth.md); names and switches: vio_config.h.
enum class Variant { kBaseline, kMdi, kDrMdi, kOrcMdi, kDrOrcMdi, kInverseDift, kMetricDift };

}  // namespace mdevio::vio
