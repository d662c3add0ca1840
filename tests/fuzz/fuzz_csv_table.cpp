// libFuzzer target: FuzzCsvTable (fuzz_harness.h). Built with -DMDEVIO_BUILD_FUZZERS=ON (clang);
// scripts/run_fuzz.sh runs it on tests/fuzz/corpus/csv_table/.
#include <cstddef>
#include <cstdint>

#include "fuzz_harness.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  (void)mdevio::fuzz::FuzzCsvTable(data, size);
  return 0;
}
