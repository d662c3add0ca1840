// mdevio_vio: monocular VIO, any integration variant (--variant), on any reader's input or the
// simulator. See vio_runner.cpp for the command lines and docs/depth.md for the variants.
#include "vio_runner.h"

int main(int argc, char** argv) { return mdevio::vio::RunVio(argc, argv, std::nullopt); }
