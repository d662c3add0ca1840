# cmake --install and find_package(mdevio) from an out-of-tree project (label install). Runs
# after the build: it installs the built libraries, it does not build them. The consumer links
# with the sanitizer when the libraries were built with one.
set(_linker_flags "")
if(MDEVIO_SANITIZE)
  set(_linker_flags "-fsanitize=${MDEVIO_SANITIZE}")
endif()
add_test(NAME install_consumer
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer.sh ${CMAKE_BINARY_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/work ${CMAKE_COMMAND} ${CMAKE_CXX_COMPILER} ${CMAKE_BUILD_TYPE}
                 "${_linker_flags}")
set_tests_properties(install_consumer PROPERTIES LABELS install TIMEOUT 600 COST 22)
