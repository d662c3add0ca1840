// The whole VIO program (argument parsing, input, depth worker, frontend, estimator, outputs),
// shared by mdevio_vio and the per-variant example programs (examples/variants/).
#pragma once

#include <optional>

#include "variant.h"

namespace mdevio::vio {

// fixed_variant: the program's variant (no --variant option); empty: mdevio_vio, where
// --variant or the configuration's `variant` key chooses. Returns the process exit code: 0 ok,
// 1 error (printed), 2 never initialized.
int RunVio(int argc, char** argv, std::optional<Variant> fixed_variant);

}  // namespace mdevio::vio
