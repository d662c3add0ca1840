# mdevio::evaluation — trajectory I/O, association, alignment, ATE and RPE. Eigen only.
add_library(mdevio_evaluation
  src/trajectory_io.cpp
  src/association.cpp
  src/alignment.cpp
  src/statistics.cpp
  src/ate.cpp
  src/rpe.cpp)
add_library(mdevio::evaluation ALIAS mdevio_evaluation)
target_include_directories(mdevio_evaluation PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(mdevio_evaluation PUBLIC Eigen3::Eigen)
target_compile_features(mdevio_evaluation PUBLIC cxx_std_17)
mdevio_set_warnings(mdevio_evaluation)

# mdevio_eval: ATE/RPE of an estimate against ground truth, from the command line.
find_package(CLI11 CONFIG)
if(CLI11_FOUND)
  add_executable(mdevio_eval tools/mdevio_eval.cpp)
  target_link_libraries(mdevio_eval PRIVATE mdevio::evaluation CLI11::CLI11)
  mdevio_set_warnings(mdevio_eval)
else()
  message(WARNING "CLI11 not found (Debian: libcli11-dev): mdevio_eval is not built")
endif()
