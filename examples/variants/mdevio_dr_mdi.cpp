// mdevio_dr_mdi — DR+MDI: MDI plus the gated depth residual r_D (paper 3.5, eq. 5).
// The variant is fixed; everything else is mdevio_vio's (same options and configuration keys):
//   mdevio_dr_mdi --sim lowtex_corridor --config config/sim_default.yaml --out traj.txt
// Its one switch, as the configuration would set it: `variant: dr_mdi` (vio_config.h ApplyVariant).
#include "vio_runner.h"

int main(int argc, char** argv) {
  return mdevio::vio::RunVio(argc, argv, mdevio::vio::Variant::kDrMdi);
}
