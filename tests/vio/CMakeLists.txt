mdevio_add_test(test_vio_config mdevio::vio_config)
mdevio_add_test(test_vio_input mdevio::vio_app)
mdevio_add_test(test_imu_noise_convention mdevio::vio_config)
# docs/configuration.md lists every key vio_config.cpp accepts, and only those.
add_test(NAME config_reference_complete
         COMMAND python3 ${PROJECT_SOURCE_DIR}/scripts/check_config_doc.py)
set_tests_properties(config_reference_complete PROPERTIES LABELS unit TIMEOUT 60)
mdevio_add_test(test_vio_stream mdevio::vio_app)
