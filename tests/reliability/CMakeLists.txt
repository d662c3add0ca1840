# Reliability (docs/reliability.md): the bad-input catalogue's remaining cases and the fault
# injection runs of mdevio_vio on simulated sequences.
mdevio_add_test(test_bad_input_catalogue mdevio::vio_app)
