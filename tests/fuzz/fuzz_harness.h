// One fuzz input through one parser: the code shared by the libFuzzer targets (fuzz_*.cpp, built
// with -DMDEVIO_BUILD_FUZZERS=ON and clang) and by test_fuzz_regressions, the GoogleTest that
// replays the committed corpora and crash inputs in every build (gcc's too).
//
// Contract checked for every input: the parser either succeeds, and then what it returns has the
// properties below, or it throws its documented exception (mdevio::datasets::DatasetError for
// the dataset readers; std::runtime_error for the VIO configuration, LoadVioConfig's contract).
// Any other exception escapes (libFuzzer reports it as a crash: an uncaught exception aborts);
// a violated property throws FuzzPropertyViolation. Memory errors and undefined behaviour are the
// sanitizers' to report. Each returns whether the parser accepted the input (the corpus test
// checks that every seed corpus has inputs of both kinds).
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace mdevio::fuzz {

struct FuzzPropertyViolation : std::logic_error {
  using std::logic_error::logic_error;
};

// CSV / whitespace tables (text_table.h) and the EuRoC csv readers built on them. The first byte
// picks what reads the rest: '0' (or any other byte: then the whole input is the table)
// ReadTextTable with commas and every field through the number parsers; '1' the same with
// whitespace; '2' the input as imu0/data.csv, '3' as cam0/data.csv, '4' as
// state_groundtruth_estimate0/data.csv of a small EuRoC folder read with ReadEuroc.
bool FuzzCsvTable(const uint8_t* data, size_t size);

// The VIO programs' YAML configuration (examples/vio/vio_config.h). The input up to a line
// "#cam0_calib_file" is the configuration, the rest (if any) is written beside it as cam0.yaml,
// the camera file VINS-Fusion's cam0_calib may name.
bool FuzzVioConfig(const uint8_t* data, size_t size);

// .npy files: ReadNpy, NpyToDoubles, ReadNpyDepth; what reads is written back and read again.
bool FuzzNpy(const uint8_t* data, size_t size);

// EuRoC / Kalibr sensor.yaml: the input read both as a camera and as an IMU file; what reads
// is written back and reads as the same calibration.
bool FuzzEurocSensorYaml(const uint8_t* data, size_t size);

// Depth PNGs: ReadDepthMap on a .png (16-bit or float32-bytes by pixel type) and ReadPng16Depth.
bool FuzzPngDepth(const uint8_t* data, size_t size);

// A scratch folder of this process (created on first use, removed at exit): under
// $MDEVIO_FUZZ_TMPDIR if set, else /dev/shm if writable, else $TMPDIR or /tmp.
const std::string& ScratchDir();

}  // namespace mdevio::fuzz
