# Simulator tests: geometry of the renderer, trajectory derivatives, IMU consistency,
# determinism and the EuRoC round trip. All run in seconds.
mdevio_add_test(test_renderer_geometry mdevio::simulator)
mdevio_add_test(test_trajectories mdevio::simulator)
mdevio_add_test(test_imu_simulator mdevio::simulator mdevio::factors)
mdevio_add_test(test_simulated_sequence mdevio::simulator mdevio::datasets)
mdevio_add_test(test_suite_claims mdevio::simulator)
mdevio_add_test(test_simulated_depth_network mdevio::simulator)
