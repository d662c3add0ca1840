# The depth priors in an estimator that owns its own ceres::Problem (README "From VINS-Mono").
# Factors (header-only) plus the affine aligner and the variance gate from mdevio::depth; no
# backend.
add_executable(foreign_estimator foreign_estimator.cpp)
target_include_directories(foreign_estimator PRIVATE ${PROJECT_SOURCE_DIR}/examples)
target_link_libraries(foreign_estimator PRIVATE mdevio::factors mdevio::depth)
mdevio_set_warnings(foreign_estimator)
