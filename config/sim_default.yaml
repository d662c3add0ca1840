# mdevio_vio configuration for the simulator suite (mdevio_vio --sim <preset>).
# Keys follow VINS-Mono's; camera, extrinsic and IMU noise come from the simulated sequence's
# calibration unless given here (image_width/height + projection_parameters, extrinsicRotation +
# extrinsicTranslation, the Kalibr noise densities accelerometer_noise_density etc. or VINS-Mono's
# per-sample acc_n/gyr_n/acc_w/gyr_w; docs/configuration.md). No freq key: every frame goes to
# the estimator.
g_norm: 9.81

# Frontend (KLT)
max_cnt: 150            # max tracked features
min_dist: 30            # min distance between features, px
F_threshold: 1.0        # fundamental-matrix RANSAC threshold, px
equalize: 1             # CLAHE before tracking

# Estimator
estimate_extrinsic: 0   # 0: fixed, 1: refine around the given value
estimate_td: 0          # 0: td fixed, 1: estimate the camera-IMU time offset from td
td: 0.0                 # camera time + td = IMU time, s
keyframe_parallax: 10.0 # px at focal 460
max_num_iterations: 8   # per solve: the whole budget offline (runs repeat bit for bit)
realtime: 0             # 1: also cap each solve at max_solver_time of wall clock (live use;
max_solver_time: 0.04   #    results then depend on the machine's load), s
window_size: 10
linear_solver: DENSE_SCHUR
num_threads: 1
pixel_sigma: 1.5        # px at focal 460
huber_loss: 1.0         # sigma units
