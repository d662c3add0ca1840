# Tests of the visual-inertial initialization (backend/).
mdevio_add_test(test_initial_sfm mdevio::backend_init)
mdevio_add_test(test_visual_inertial_alignment mdevio::backend_init)
mdevio_add_test(test_initializer mdevio::backend_init)
# On a simulator sequence (true projections of rendered surface points).
mdevio_add_test(test_initializer_simulator mdevio::backend_init mdevio::simulator)
