foreach(t test_so3 test_imu_preintegration test_imu_factor test_reprojection_factor
          test_depth_prior_factor test_ordinal_hinge_factor test_marginalization
          test_factor_graph_solve)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${t}.cpp)
    mdevio_add_test(${t} mdevio::factors)
    target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/examples)
  endif()
endforeach()
