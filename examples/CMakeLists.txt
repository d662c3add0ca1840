add_executable(factor_graph_demo factor_graph_demo.cpp)
target_link_libraries(factor_graph_demo PRIVATE mdevio::factors)
mdevio_set_warnings(factor_graph_demo)

add_subdirectory(vio)
add_subdirectory(frontend_suite)
add_subdirectory(variants)
