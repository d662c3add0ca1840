// Replays every committed fuzz input through its harness (fuzz_harness.h): the seed corpora in
// tests/fuzz/corpus/<target>/ and the inputs of crashes found and fixed in
// tests/fuzz/regressions/<target>/. Each must read or fail with the parser's documented exception
// (the harness swallows exactly that one), and what reads must have the harness's properties.
#include <algorithm>
#include <cstdio>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <ostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "fuzz/fuzz_harness.h"

namespace fs = std::filesystem;

namespace {

struct Target {
  const char* name;
  bool (*run)(const uint8_t*, size_t);
};

// Test names and failure messages show the target's name.
void PrintTo(const Target& t, std::ostream* os) { *os << t.name; }

const Target kTargets[] = {
    {"csv_table", mdevio::fuzz::FuzzCsvTable},
    {"vio_config", mdevio::fuzz::FuzzVioConfig},
    {"npy", mdevio::fuzz::FuzzNpy},
    {"euroc_sensor_yaml", mdevio::fuzz::FuzzEurocSensorYaml},
    {"png_depth", mdevio::fuzz::FuzzPngDepth},
};

std::vector<fs::path> FilesIn(const fs::path& dir) {
  std::vector<fs::path> files;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename().string()[0] != '.') files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

// Runs the harness on one file: whether the parser accepted it. A failure names the file and
// what went wrong.
bool Replay(const Target& target, const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  EXPECT_TRUE(in) << file;
  const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                   std::istreambuf_iterator<char>());
  try {
    return target.run(bytes.data(), bytes.size());
  } catch (const mdevio::fuzz::FuzzPropertyViolation& e) {
    ADD_FAILURE() << file << ": property violated: " << e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << file << ": undocumented exception: " << e.what();
  } catch (...) {
    ADD_FAILURE() << file << ": non-standard exception";
  }
  return false;
}

class FuzzReplay : public ::testing::TestWithParam<Target> {};

TEST_P(FuzzReplay, SeedCorpusReadsOrFailsCleanly) {
  const fs::path dir = fs::path(MDEVIO_SOURCE_DIR) / "tests/fuzz/corpus" / GetParam().name;
  const std::vector<fs::path> files = FilesIn(dir);
  // A missing or renamed folder must not pass as "nothing to replay".
  ASSERT_GE(files.size(), 3u) << "seed corpus " << dir << " is missing or nearly empty";
  int accepted = 0;
  for (const fs::path& f : files) {
    const bool ok = Replay(GetParam(), f);
    std::printf("  %s %s\n", ok ? "accepted" : "rejected", f.filename().c_str());
    accepted += ok;
  }
  // Seeds on both sides: valid files (so the harness reaches the code after parsing) and
  // rejected ones (the error paths).
  EXPECT_GT(accepted, 0) << "no seed in " << dir << " is accepted";
  EXPECT_LT(accepted, static_cast<int>(files.size())) << "every seed in " << dir << " is accepted";
}

TEST_P(FuzzReplay, FixedCrashInputsReadOrFailCleanly) {
  const fs::path dir = fs::path(MDEVIO_SOURCE_DIR) / "tests/fuzz/regressions" / GetParam().name;
  for (const fs::path& f : FilesIn(dir)) Replay(GetParam(), f);
}

INSTANTIATE_TEST_SUITE_P(Targets, FuzzReplay, ::testing::ValuesIn(kTargets),
                         [](const ::testing::TestParamInfo<Target>& info) {
                           return std::string(info.param.name);
                         });

}  // namespace
