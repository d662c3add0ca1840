# Reliability (docs/reliability.md): the bad-input catalogue's remaining cases and the fault
# injection runs of mdevio_vio on simulated sequences.
mdevio_add_test(test_bad_input_catalogue mdevio::vio_app)

# Bad frames inside a dataset folder: skipped, named and counted (docs/reliability.md, case 17).
add_test(NAME reliability_bad_frames
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vio_bad_frames.sh
                 $<TARGET_FILE:mdevio_simulate> $<TARGET_FILE:mdevio_vio>
                 ${PROJECT_SOURCE_DIR}/config/sim_default.yaml ${CMAKE_CURRENT_BINARY_DIR}/bad_frames)
set_tests_properties(reliability_bad_frames PROPERTIES LABELS e2e TIMEOUT 600 COST 19)

# Fault injection (docs/reliability.md, "Fault injection"): 20 s of the textured room, seed 1,
# each fault at 8 s; the run must finish, say what happened, and stay below the ATE bound.
# Measured without faults 5.3 mm (baseline and DR+MDI); with each fault the value in the
# comment, bound about 2-3x that. The room is rendered once (fixture fault_room, with both
# simulated networks) and read as a EuRoC folder by the eight runs on it: rendering is about
# 80 % of such a run's time. The corridor's run renders its own (--sim).
set(_fault_room ${CMAKE_CURRENT_BINARY_DIR}/fault_room)
add_test(NAME reliability_fault_room_render
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/render_preset.sh
                 $<TARGET_FILE:mdevio_simulate> ${_fault_room} rich_handheld 1 20)
# COST (here and below: seconds measured in Release): ctest -j starts the costliest tests first
# when it has no timings of its own (a fresh clone, as in CI), so that the long script-driven
# tests, declared last, do not leave one core idle at the end.
set_tests_properties(reliability_fault_room_render PROPERTIES FIXTURES_SETUP fault_room
                     LABELS e2e TIMEOUT 600 COST 60)
add_test(NAME reliability_fault_room_remove COMMAND ${CMAKE_COMMAND} -E rm -rf ${_fault_room})
set_tests_properties(reliability_fault_room_remove PROPERTIES FIXTURES_CLEANUP fault_room
                     LABELS e2e)
function(mdevio_fault_test_on source name max_ate expect)
  add_test(NAME reliability_fault_${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vio_fault.sh $<TARGET_FILE:mdevio_vio>
                   $<TARGET_FILE:mdevio_eval> ${PROJECT_SOURCE_DIR}/config/sim_default.yaml
                   ${CMAKE_CURRENT_BINARY_DIR}/fault_${name} ${source} 1 20 ${max_ate}
                   "${expect}" ${ARGN})
  set_tests_properties(reliability_fault_${name} PROPERTIES LABELS e2e TIMEOUT 600 COST 10)
endfunction()
# The room's runs; those of DR+MDI read the stable network's maps the render holds, with its
# latency (44 ms), as --sim delivers them.
function(mdevio_fault_test name max_ate expect)
  mdevio_fault_test_on(${_fault_room} ${name} ${max_ate} "${expect}" ${ARGN})
  set_tests_properties(reliability_fault_${name} PROPERTIES FIXTURES_REQUIRED fault_room)
endfunction()
set(_stable_maps --key "depth_source: files" --key "depth_folder: mav0/depth_stable"
                 --key "depth_latency: 0.044")
# The low-texture corridor diverged after a 0.5 s IMU gap (ATE 3.56 m, scale 0.29, no failure
# detected) until IMU factors across a gap were down-weighted (ImuGapFactor): 20.1 mm, against
# 24.2 mm without the gap.
mdevio_fault_test_on(lowtex_corridor imu_gap_lowtex 0.05
                     "IMU input: .* 1 gaps longer than max_imu_gap_s" --fault imu_gap=8:0.5)
set_tests_properties(reliability_fault_imu_gap_lowtex PROPERTIES COST 36)
mdevio_fault_test(drop_frames 0.03 "faults injected: [1-9][0-9]* frames dropped"
                  --fault drop_frames=0.1)                                        # 11.4 mm
mdevio_fault_test(imu_gap 0.015 "IMU input: .* 1 gaps longer than max_imu_gap_s"
                  --fault imu_gap=8:0.5)             # 5.9 mm (40.4 without ImuGapFactor)
# The step at 8 s is said by the IMU consistency monitor at 8.9 s (chi2 163x the run's level).
mdevio_fault_test(acc_bias_step 0.06 "\\[ +8\\.[0-9]+ s\\] warning: IMU and vision disagree"
                  --fault acc_bias_step=8:0.2)                                    # 24.6 mm
mdevio_fault_test(black_frame 0.02 "1 black and 0 blurred frames"
                  --fault black_frame=8)                                          # 7.1 mm
mdevio_fault_test(blur 0.025 "0 black and [1-9][0-9]* blurred frames"
                  --fault blur=8:1)                                               # 8.7 mm
mdevio_fault_test(depth_nan 0.015 "alignment valid on 0% of tracked frames"
                  --variant dr_mdi ${_stable_maps} --fault depth_nan)             # 5.3 mm
# Noise maps: the rank test refuses ~96 % of their fits, so few features get an MDI depth (95,
# against 1845 from the stable network; 1172 before the test); 5.3 mm.
mdevio_fault_test(depth_garbage 0.015 "MDI initialized [0-9]{1,3} features"
                  --variant dr_mdi ${_stable_maps} --fault depth_garbage)
mdevio_fault_test(depth_throw 0.015 "frames with a usable map 0%"
                  --variant dr_mdi ${_stable_maps} --fault depth_throw)           # 5.3 mm
mdevio_fault_test(depth_slow 0.015 "[1-9][0-9]* dropped \\(queue\\)"
                  --variant dr_mdi ${_stable_maps} --fault depth_slow=10)         # 5.3 mm

# Endurance in short: 60 s of long_ground_10hz, resident memory flat over the second half
# (measured +0.0 MB at 120 s; the 20-minute run and its plot: docs/reliability.md).
add_test(NAME reliability_endurance_short
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/endurance_short.sh $<TARGET_FILE:mdevio_vio>
                 ${CMAKE_CURRENT_BINARY_DIR}/endurance 60 5)
set_tests_properties(reliability_endurance_short PROPERTIES LABELS e2e TIMEOUT 900 COST 80)

# Relative depth paths: next to the configuration file, and an error naming the places tried.
add_test(NAME reliability_depth_paths
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vio_depth_paths.sh
                 $<TARGET_FILE:mdevio_simulate> $<TARGET_FILE:mdevio_vio>
                 ${CMAKE_CURRENT_BINARY_DIR}/depth_paths)
set_tests_properties(reliability_depth_paths PROPERTIES LABELS e2e TIMEOUT 600 COST 20)
