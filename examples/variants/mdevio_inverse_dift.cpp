// mdevio_inverse_dift — Inverse DIFT: inverse depth injected into the tracking image (paper 3.2).
// The variant is fixed; everything else is mdevio_vio's (same options and configuration keys):
//   mdevio_inverse_dift --sim lowtex_corridor --config config/sim_default.yaml --out traj.txt
// Its one switch, as the configuration would set it: `variant: inverse_dift` (vio_config.h ApplyVariant).
#include "vio_runner.h"

int main(int argc, char** argv) {
  return mdevio::vio::RunVio(argc, argv, mdevio::vio::Variant::kInverseDift);
}
