# mdevio_vio: the baseline VIO program (KLT frontend + sliding-window smoother).
find_package(CLI11 CONFIG REQUIRED)
find_package(yaml-cpp REQUIRED)
add_executable(mdevio_vio mdevio_vio.cpp)
target_link_libraries(mdevio_vio PRIVATE
  mdevio::backend mdevio::frontend mdevio::datasets mdevio::simulator CLI11::CLI11 yaml-cpp)
mdevio_set_warnings(mdevio_vio)
