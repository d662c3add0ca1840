foreach(t test_trajectory_io test_association test_alignment test_ate test_rpe test_evo_oracle)
  mdevio_add_test(${t} mdevio::evaluation)
endforeach()

# The command-line tool: a clear failure on a missing file, and evo's KITTI 00 numbers.
if(TARGET mdevio_eval)
  add_test(NAME mdevio_eval_missing_file
           COMMAND mdevio_eval --gt ${CMAKE_CURRENT_BINARY_DIR}/no_such_gt.txt
                               --est ${CMAKE_CURRENT_BINARY_DIR}/no_such_est.txt)
  set_tests_properties(mdevio_eval_missing_file PROPERTIES
    PASS_REGULAR_EXPRESSION "no_such_gt.txt: cannot open file" LABELS unit TIMEOUT 60)
  set(_kitti ${PROJECT_SOURCE_DIR}/../shared/data/evo_kitti00)
  if(EXISTS ${_kitti}/KITTI_00_gt.txt)
    add_test(NAME mdevio_eval_kitti00_oracle
             COMMAND mdevio_eval --gt ${_kitti}/KITTI_00_gt.txt --est ${_kitti}/KITTI_00_ORB.txt
                                 --gt-format kitti --est-format kitti --align se3
                                 --rpe-pairs est --rpe-delta 10)
    set_tests_properties(mdevio_eval_kitti00_oracle PROPERTIES
      PASS_REGULAR_EXPRESSION "ATE translation +1\\.3034 +1\\.1570 +1\\.0656 +3\\.5879.*RPE translation 10m +0\\.2263 +0\\.1690"
      LABELS data TIMEOUT 60)
  endif()
endif()

# The batch runner's tables and merge (scripts/batch.py, scripts/batch_report.py; standard library).
add_test(NAME batch_tables
         COMMAND python3 -W error::ResourceWarning ${CMAKE_CURRENT_SOURCE_DIR}/test_batch_tables.py)
set_tests_properties(batch_tables PROPERTIES LABELS unit TIMEOUT 60)
