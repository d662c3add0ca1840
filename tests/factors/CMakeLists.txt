foreach(t test_so3 test_imu_preintegration test_imu_factor test_reprojection_factor
          test_depth_prior_factor test_ordinal_hinge_factor test_marginalization
          test_factor_graph_solve)
  mdevio_add_test(${t} mdevio::factors)
endforeach()
# The end-to-end solve shares its problem with the example program.
target_include_directories(test_factor_graph_solve PRIVATE ${PROJECT_SOURCE_DIR}/examples)
