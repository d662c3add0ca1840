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
# Depth variants through their example programs and the simulated networks (docs/depth.md):
# DR+OrC+MDI on 40 s of the 10 Hz ground robot, measured ATE 3.13 cm (bound 7 cm), 64.6 priors
# per tracked frame (min 50; nearly all r_O: r_D only tops up the geometry), 1723 MDI features
# (min 500; 2636 without mdi_gate), every frame with a map (min 95 %).
add_test(NAME vio_e2e_dr_orc_mdi_long_ground
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vio_e2e_depth.sh
                 $<TARGET_FILE:mdevio_dr_orc_mdi> ${_eval} ${_config}
                 ${CMAKE_CURRENT_BINARY_DIR}/dr_orc_mdi long_ground_10hz 1 40 sim_stable
                 0.07 0.95 50 500)
# Inverse DIFT on 10 s of the textured room: measured 6.5 mm (bound 2 cm, the baseline's).
add_test(NAME vio_e2e_inverse_dift_rich_handheld
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vio_e2e_depth.sh
                 $<TARGET_FILE:mdevio_inverse_dift> ${_eval} ${_config}
                 ${CMAKE_CURRENT_BINARY_DIR}/inverse_dift rich_handheld 1 10 sim_stable
                 0.02 0.95 0 0)
# DR+MDI with the flicker network (gates on) through mdevio_vio --variant: 12 s of the corridor,
# measured 1.22 cm (bound 3 cm), 48 MDI features (min 20: mdi_gate refuses most of the flicker
# network's; 474 without it); 0.4 r_D per frame are left.
add_test(NAME vio_e2e_dr_mdi_flicker_lowtex
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vio_e2e_depth.sh ${_vio} ${_eval} ${_config}
                 ${CMAKE_CURRENT_BINARY_DIR}/dr_mdi_flicker lowtex_corridor 1 12 sim_flicker
                 0.03 0.95 0 20 --variant dr_mdi)
# The batch runner and its report (scripts/batch.py, docs/evaluation.md): measured ATE 2-5 mm
# (bound 2 cm).
add_test(NAME batch_e2e
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/batch_e2e.sh ${CMAKE_BINARY_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/batch 0.02)
set_tests_properties(batch_e2e PROPERTIES LABELS e2e TIMEOUT 600 COST 20)
# VINS-Mono's freq: 4 s of the 20 Hz textured room with freq 10 sends every second frame to the
# estimator (frames 2, 4, ...); without the key every frame.
add_test(NAME vio_freq_halves_the_estimator_frames
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vio_freq.sh ${_vio} ${_config}
                 ${CMAKE_CURRENT_BINARY_DIR}/freq rich_handheld 1 4)
set_tests_properties(vio_freq_halves_the_estimator_frames vio_e2e_rich_handheld
                     vio_e2e_fast_stairwell_no_reset
                     vio_repeatable_under_load vio_e2e_dr_orc_mdi_long_ground
                     vio_e2e_inverse_dift_rich_handheld vio_e2e_dr_mdi_flicker_lowtex PROPERTIES
                     LABELS e2e TIMEOUT 600)
# ctest -j starts the costliest first without timings of its own (a fresh clone, as in CI);
# seconds measured in Release.
set_tests_properties(vio_e2e_dr_orc_mdi_long_ground PROPERTIES COST 58)
set_tests_properties(vio_e2e_fast_stairwell_no_reset PROPERTIES COST 36)
set_tests_properties(vio_repeatable_under_load PROPERTIES COST 35)
set_tests_properties(vio_e2e_dr_mdi_flicker_lowtex PROPERTIES COST 26)
set_tests_properties(vio_e2e_rich_handheld PROPERTIES COST 24)
set_tests_properties(vio_e2e_inverse_dift_rich_handheld PROPERTIES COST 23)
set_tests_properties(vio_freq_halves_the_estimator_frames PROPERTIES COST 20)
