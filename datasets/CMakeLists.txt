# Dataset readers and the simulator: outside the estimator, which never sees a file format.
add_subdirectory(readers)
add_subdirectory(simulator)
