find_package(GTest REQUIRED)
include(GoogleTest)

# mdevio_add_test(<name> [LIBS...]): one GoogleTest executable from <name>.cpp.
function(mdevio_add_test name)
  add_executable(${name} ${name}.cpp)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(${name} PRIVATE GTest::gtest_main ${ARGN})
  mdevio_set_warnings(${name})
  # MDEVIO_SHARED_DATA: the reference files in ../shared/data; tests skip when absent.
  # MDEVIO_SOURCE_DIR: the checkout (for config/ files).
  target_compile_definitions(${name} PRIVATE
    MDEVIO_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
    MDEVIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

foreach(dir factors frontend backend_init backend evaluation datasets simulator vio)
  add_subdirectory(${dir})
endforeach()
