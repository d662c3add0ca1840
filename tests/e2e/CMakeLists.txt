# End-to-end tests of mdevio_vio on simulated sequences (label e2e). The bounds and the values
# measured when they were set are in docs/backend.md ("Tests").
set(_vio $<TARGET_FILE:mdevio_vio>)
set(_eval $<TARGET_FILE:mdevio_eval>)
set(_config ${PROJECT_SOURCE_DIR}/config/sim_default.yaml)

# 12 s of the textured handheld room: measured ATE 5.1 mm (bound 2 cm), coverage 0.958 (bound
# 0.9; initialized at 0.5 s).
add_test(NAME vio_e2e_rich_handheld
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vio_e2e.sh ${_vio} ${_eval} ${_config}
                 ${CMAKE_CURRENT_BINARY_DIR}/rich_handheld rich_handheld 1 12 0.02 0.9)
# The same input twice under a CPU hog gives the same bytes (fast_stairwell: fast motion,
# marginalization of both kinds, outlier removal).
add_test(NAME vio_repeatable_under_load
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vio_repeatable.sh ${_vio} ${_config}
                 ${CMAKE_CURRENT_BINARY_DIR}/repeatable fast_stairwell 1 8)
set_tests_properties(vio_e2e_rich_handheld vio_repeatable_under_load PROPERTIES
                     LABELS e2e TIMEOUT 600)
