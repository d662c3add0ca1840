find_package(benchmark REQUIRED)

# mdevio_add_benchmark(<name> [LIBS...]): one Google Benchmark executable from <name>.cpp.
function(mdevio_add_benchmark name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE benchmark::benchmark ${ARGN})
  mdevio_set_warnings(${name})
endfunction()

mdevio_add_benchmark(bench_imu mdevio::factors)
mdevio_add_benchmark(bench_visual_factors mdevio::factors)
mdevio_add_benchmark(bench_marginalization mdevio::factors)
mdevio_add_benchmark(bench_frontend mdevio::frontend opencv_imgproc)
