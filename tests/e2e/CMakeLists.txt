# End-to-end tests of mdevio_vio on simulated sequences (label e2e). The bounds and the values
# measured when they were set are in docs/backend.md ("Tests").
set(_vio $<TARGET_FILE:mdevio_vio>)
set(_eval $<TARGET_FILE:mdevio_eval>)
set(_config ${PROJECT_SOURCE_DIR}/config/sim_default.yaml)

# 12 s of the textured handheld room: measured ATE 5.1 mm (bound 2 cm), coverage 0.958 (bound
# 0.9; initialized at 0.5 s).
add_test(NAME vio_e2e_rich_handheld
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vio_e2e.sh ${_vio} ${_eval} ${_config}
                 ${CMAKE_CURRENT_BINARY_DIR}/rich_handheld rich_handheld 1 12 0.02 0.9 0)
# The whole fast low-texture stairwell (20 s, up to ~4 rad/s): thin moments, no divergence, so
# no re-initialization. Measured ATE 1.09 cm (bound 3 cm), 0 re-initializations; before the
# failure policy of 2026-12-18 (reset below 10 tracked features): 1 re-initialization, 8.9 cm.
add_test(NAME vio_e2e_fast_stairwell_no_reset
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vio_e2e.sh ${_vio} ${_eval} ${_config}
                 ${CMAKE_CURRENT_BINARY_DIR}/fast_stairwell fast_stairwell 1 20 0.03 0.95 0)
# The same input twice under a CPU hog gives the same bytes (fast_stairwell: fast motion,
# marginalization of both kinds, outlier removal).
add_test(NAME vio_repeatable_under_load
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vio_repeatable.sh ${_vio} ${_config}
                 ${CMAKE_CURRENT_BINARY_DIR}/repeatable fast_stairwell 1 8)
set_tests_properties(vio_e2e_rich_handheld vio_e2e_fast_stairwell_no_reset
                     vio_repeatable_under_load PROPERTIES
                     LABELS e2e TIMEOUT 600)
