mdevio_add_test(test_feature_manager mdevio::backend)
mdevio_add_test(test_sliding_window_estimator mdevio::backend)
