mdevio_add_test(test_vio_config mdevio::vio_config)
mdevio_add_test(test_vio_input mdevio::vio_app)
mdevio_add_test(test_imu_noise_convention mdevio::vio_config)
