# mdevio_vio configuration for EuRoC MAV (cam0), VINS-Mono's euroc_config.yaml values.
# The camera intrinsics below are cam0's; omit them to use the sequence's sensor.yaml.
model_type: PINHOLE
image_width: 752
image_height: 480
distortion_parameters:
  k1: -2.917e-01
  k2: 8.228e-02
  p1: 5.333e-05
  p2: -1.578e-04
projection_parameters:
  fx: 4.616e+02
  fy: 4.603e+02
  cx: 3.630e+02
  cy: 2.481e+02

# Camera in the IMU frame (EuRoC: body = IMU, so this is T_BS of cam0), row-major.
extrinsicRotation:
  rows: 3
  cols: 3
  dt: d
  data: [0.0148655429818, -0.999880929698, 0.00414029679422,
         0.999557249008, 0.0149672133247, 0.025715529948,
         -0.0257744366974, 0.00375618835797, 0.999660727178]
extrinsicTranslation:
  rows: 3
  cols: 1
  dt: d
  data: [-0.0216401454975, -0.064676986768, 0.00981073058949]

# IMU noise as continuous-time densities (Kalibr keys): VINS-Mono's inflated EuRoC numbers used
# as densities, as this file always did. (VINS-Mono's own keys acc_n, gyr_n, acc_w, gyr_w would
# mean per-sample standard deviations; docs/configuration.md.)
accelerometer_noise_density: 0.08
gyroscope_noise_density: 0.004
accelerometer_random_walk: 0.00004
gyroscope_random_walk: 2.0e-6
g_norm: 9.81007

max_cnt: 150
min_dist: 30
F_threshold: 1.0
equalize: 1
estimate_extrinsic: 0
estimate_td: 0
td: 0.0
keyframe_parallax: 10.0
max_num_iterations: 8   # per solve; offline this is the whole budget
realtime: 0             # 1: also cap each solve at max_solver_time (s) of wall clock
max_solver_time: 0.04
