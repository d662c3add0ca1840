# Tests of the frontend (mdevio::frontend): camera models, depth sampling, DIFT composition,
# fundamental RANSAC and the KLT tracker. OpenCV modules the tests use directly for references
# and synthetic images are linked here (the frontend links them privately).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs video calib3d)
foreach(t test_camera_models test_depth_sampling test_dift test_fundamental_rejection
          test_shi_tomasi_detector test_klt_tracker test_occlusion_edges)
  mdevio_add_test(${t} mdevio::frontend opencv_imgproc opencv_calib3d)
endforeach()
# Real EuRoC images from ../shared/data (skips when absent).
mdevio_add_test(test_tracker_on_euroc mdevio::frontend opencv_imgcodecs opencv_video)
# DIFT on a real TartanAir image with true depth (reads the .npy with mdevio::datasets).
mdevio_add_test(test_dift_on_tartanair mdevio::frontend mdevio::datasets opencv_imgcodecs
                opencv_imgproc)
# Tracking statistics on the simulator's sequences.
mdevio_add_test(test_tracker_on_simulator mdevio::frontend mdevio::simulator opencv_imgproc)
target_include_directories(test_tracker_on_simulator PRIVATE ${PROJECT_SOURCE_DIR}/examples)
