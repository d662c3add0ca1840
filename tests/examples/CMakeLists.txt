# Example programs run as tests.
# foreign_estimator (examples/foreign_estimator): exit 0 (both solves converged and the depth
# priors reduced the inverse-depth error), and the reduction is at least 20 %: measured on the
# default seed 3, relative RMSE 26.94 % without priors -> 17.35 % with (ratio 0.64; seeds 1-10
# 0.54-0.83), position RMSE 1.1 mm -> 3.2 mm.
if(TARGET foreign_estimator)
  add_test(NAME foreign_estimator_example
           COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:foreign_estimator> -DMAX_PERCENT=80
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/check_foreign_estimator.cmake)
  set_tests_properties(foreign_estimator_example PROPERTIES LABELS unit TIMEOUT 60)
endif()
