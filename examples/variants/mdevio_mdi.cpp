// mdevio_mdi — MDI: new features take their inverse depth from the aligned network (paper 3.4).
// The variant is fixed; everything else is mdevio_vio's (same options and configuration keys):
//   mdevio_mdi --sim lowtex_corridor --config config/sim_default.yaml --out traj.txt
// Its one switch, as the configuration would set it: `variant: mdi` (vio_config.h ApplyVariant).
#include "vio_runner.h"

int main(int argc, char** argv) {
  return mdevio::vio::RunVio(argc, argv, mdevio::vio::Variant::kMdi);
}
