find_package(GTest REQUIRED)
include(GoogleTest)

# Labels (docs/README "Tests"): unit (self-contained), data (reads ../shared/data, skips when it
# is absent), e2e (whole programs on simulated sequences), install (cmake --install and an
# out-of-tree consumer, tests/install/). Each test has a timeout.
# mdevio_add_test(<name> [LIBS...]): one GoogleTest executable from <name>.cpp, labelled data
# when its source refers to MDEVIO_SHARED_DATA, unit otherwise.
function(mdevio_add_test name)
  add_executable(${name} ${name}.cpp)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(${name} PRIVATE GTest::gtest_main ${ARGN})
  mdevio_set_warnings(${name})
  # The test code itself at -O1 in Release (the libraries it tests keep -O3): the Eigen- and
  # autodiff-heavy test files compile about a fifth faster, and they run in seconds either way.
  target_compile_options(${name} PRIVATE $<$<CONFIG:Release>:-O1>)
  # MDEVIO_SHARED_DATA: the reference files in ../shared/data; tests skip when absent.
  # MDEVIO_SOURCE_DIR: the checkout (for config/ files).
  target_compile_definitions(${name} PRIVATE
    MDEVIO_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
    MDEVIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  file(READ ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp _source)
  string(FIND "${_source}" "MDEVIO_SHARED_DATA" _uses_data)
  if(_uses_data EQUAL -1)
    set(_label unit)
  else()
    set(_label data)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${_label} TIMEOUT 900)
endfunction()

foreach(dir factors frontend depth backend_init backend evaluation datasets simulator vio e2e
            reliability install fuzz)
  add_subdirectory(${dir})
endforeach()
if(MDEVIO_HAVE_ROSBAG)
  add_subdirectory(ros)
endif()
if(MDEVIO_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
