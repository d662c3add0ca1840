# A project outside the tree that uses the installed mdevio package (tests/install/
# install_consumer.sh configures it with CMAKE_PREFIX_PATH = the install prefix).
cmake_minimum_required(VERSION 3.16)
project(mdevio_consumer LANGUAGES CXX)

# The factors component alone must not pull in OpenCV.
find_package(mdevio 0.1 CONFIG REQUIRED COMPONENTS factors)
if(NOT TARGET mdevio::factors)
  message(FATAL_ERROR "mdevio::factors missing after find_package(mdevio COMPONENTS factors)")
endif()
if(TARGET opencv_core OR TARGET mdevio::depth)
  message(FATAL_ERROR "find_package(mdevio COMPONENTS factors) loaded OpenCV or the libraries")
endif()

# Then everything.
find_package(mdevio 0.1 CONFIG REQUIRED)
foreach(t mdevio::factors mdevio::frontend mdevio::depth mdevio::backend_init mdevio::backend)
  if(NOT TARGET ${t})
    message(FATAL_ERROR "${t} missing after find_package(mdevio)")
  endif()
endforeach()

add_executable(factors_only factors_only.cpp)
target_link_libraries(factors_only PRIVATE mdevio::factors)

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE mdevio::factors mdevio::depth mdevio::backend)
