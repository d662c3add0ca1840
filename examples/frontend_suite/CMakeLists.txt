# frontend_suite_stats: the tracker's statistics on the whole simulator suite (docs/frontend.md).
# tracking_stats.h is shared with tests/frontend/test_tracker_on_simulator.cpp.
find_package(CLI11 CONFIG REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc)
add_executable(frontend_suite_stats frontend_suite_stats.cpp)
target_include_directories(frontend_suite_stats PRIVATE ${PROJECT_SOURCE_DIR}/examples)
target_link_libraries(frontend_suite_stats PRIVATE mdevio::frontend mdevio::simulator CLI11::CLI11 opencv_imgproc)
# euroc_mav reads its real trajectory from ../shared/data (next to the repository) by default.
target_compile_definitions(frontend_suite_stats PRIVATE
  MDEVIO_DEFAULT_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
mdevio_set_warnings(frontend_suite_stats)
