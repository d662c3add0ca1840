find_package(benchmark REQUIRED)

# mdevio_add_benchmark(<name> [LIBS...]): one Google Benchmark executable from <name>.cpp.
function(mdevio_add_benchmark name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE benchmark::benchmark ${ARGN})
  mdevio_set_warnings(${name})
endfunction()

foreach(b bench_imu bench_visual_factors bench_marginalization)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${b}.cpp)
    mdevio_add_benchmark(${b} mdevio::factors)
  endif()
endforeach()
