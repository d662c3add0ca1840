add_executable(factor_graph_demo factor_graph_demo.cpp)
target_link_libraries(factor_graph_demo PRIVATE mdevio::factors)
mdevio_set_warnings(factor_graph_demo)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/vio/CMakeLists.txt)
  add_subdirectory(vio)
endif()
add_subdirectory(frontend_suite)
