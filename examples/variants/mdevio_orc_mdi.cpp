// mdevio_orc_mdi — OrC+MDI: MDI plus pair-wise ordinal hinges r_O (paper 3.6, eq. 6).
// The variant is fixed; everything else is mdevio_vio's (same options and configuration keys):
//   mdevio_orc_mdi --sim lowtex_corridor --config config/sim_default.yaml --out traj.txt
// Its one switch, as the configuration would set it: `variant: orc_mdi` (vio_config.h ApplyVariant).
#include "vio_runner.h"

int main(int argc, char** argv) {
  return mdevio::vio::RunVio(argc, argv, mdevio::vio::Variant::kOrcMdi);
}
