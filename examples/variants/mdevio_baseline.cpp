// mdevio_baseline — VINS-Mono-class baseline: no depth.
// The variant is fixed; everything else is mdevio_vio's (same options and configuration keys):
//   mdevio_baseline --sim lowtex_corridor --config config/sim_default.yaml --out traj.txt
// Its one switch, as the configuration would set it: `variant: baseline` (vio_config.h ApplyVariant).
#include "vio_runner.h"

int main(int argc, char** argv) {
  return mdevio::vio::RunVio(argc, argv, mdevio::vio::Variant::kBaseline);
}
