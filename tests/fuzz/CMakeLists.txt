# Fuzzing (docs/reliability_ci.md). The harnesses (fuzz_harness.h) are built in every build: the
# unit test test_fuzz_regressions replays the committed seed corpora (corpus/<target>/) and the
# inputs of fixed crashes (regressions/<target>/) through them, so that gcc's build checks them
# too. The libFuzzer executables fuzz_<target> only with -DMDEVIO_BUILD_FUZZERS=ON (clang);
# scripts/run_fuzz.sh builds and runs them.
add_library(mdevio_fuzz_datasets STATIC fuzz_scratch.cpp fuzz_harness_datasets.cpp)
target_link_libraries(mdevio_fuzz_datasets PUBLIC mdevio::datasets PRIVATE opencv_imgcodecs)
mdevio_set_warnings(mdevio_fuzz_datasets)
add_library(mdevio_fuzz_vio STATIC fuzz_harness_vio.cpp)
target_link_libraries(mdevio_fuzz_vio PUBLIC mdevio_fuzz_datasets PRIVATE mdevio::vio_config)
mdevio_set_warnings(mdevio_fuzz_vio)

mdevio_add_test(test_fuzz_regressions mdevio_fuzz_datasets mdevio_fuzz_vio)

if(MDEVIO_BUILD_FUZZERS)
  # Coverage feedback from the code under fuzz: the readers, the VIO configuration, the harnesses.
  foreach(lib mdevio_datasets mdevio_vio_config mdevio_fuzz_datasets mdevio_fuzz_vio)
    target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link)
  endforeach()
  foreach(target csv_table npy euroc_sensor_yaml png_depth vio_config)
    add_executable(fuzz_${target} fuzz_${target}.cpp)
    if(target STREQUAL "vio_config")
      target_link_libraries(fuzz_${target} PRIVATE mdevio_fuzz_vio)
    else()
      target_link_libraries(fuzz_${target} PRIVATE mdevio_fuzz_datasets)
    endif()
    target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer-no-link)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
    mdevio_set_warnings(fuzz_${target})
  endforeach()
endif()
