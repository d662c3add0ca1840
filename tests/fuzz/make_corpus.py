#!/usr/bin/env python3
"""Writes the seed corpora tests/fuzz/corpus/<target>/ and the libFuzzer dictionaries
tests/fuzz/dict/<target>.dict (committed; rerun after editing this file or the VIO keys).

A handful of valid files and edge cases per fuzz target, written from scratch (no dataset files
are copied): the fuzzer mutates them, test_fuzz_regressions replays them in every build.
Standard library only.
"""
import os
import re
import struct
import sys
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))


def write(target, name, data):
    d = os.path.join(HERE, "corpus", target)
    os.makedirs(d, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


# --- csv_table: first byte '0' comma table, '1' whitespace table, '2' imu0/data.csv,
# '3' cam0/data.csv, '4' state_groundtruth_estimate0/data.csv (fuzz_harness.h) ---
IMU_HEADER = ("#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
              "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n")
GT_HEADER = "#timestamp," + ",".join("c%d" % i for i in range(16)) + "\n"
write("csv_table", "comma_plain", "0#timestamp,a,b\n1,2.5,3\n2,-1e3,+4\n3,0x10,007\n")
write("csv_table", "comma_edges",
      "0 # comment\r\n\r\n,,\n1,,\n9223372036854775807,1.7976931348623157e308,nan\n"
      "-9223372036854775809,1e999,-0\n\t 4 , 5 ,\n")
write("csv_table", "whitespace", "1# tartanair poses\n1.0 2 3 4 5 6 7\n  2\t3  4\n\n3 inf -inf\n")
write("csv_table", "imu_valid",
      "2" + IMU_HEADER + "1000,0.01,-0.02,0.03,9.8,0.1,-0.2\n"
      "6000,0.01,-0.02,0.03,9.81,0.1,-0.2\n11000,1e-3,2E-3,+3,9.8,0,0\n")
write("csv_table", "imu_bad", "2" + IMU_HEADER + "1000,0,0,0,0,0,9.8\n1000,0,0,0,0,0,9.8\n"
      "900,0,0,0\n2000,0,0,0,0,0,9.8,1\n")
write("csv_table", "cam_frames", "3#timestamp [ns],filename\n1000,1000.png\n2000,1000.png\n"
      "3000, 1000.png \n")
write("csv_table", "cam_missing_image", "3#timestamp [ns],filename\n1000,nope.png\n")
gt_row = "1000,1,2,3,1,0,0,0,0.1,0.2,0.3,0,0,0,0,0,0\n"
write("csv_table", "gt_valid", "4" + GT_HEADER + gt_row +
      "2000,1,2,3,0.70710678,0.70710678,0,0,0,0,0,0.001,0.002,0.003,0.1,0.2,0.3\n")
write("csv_table", "gt_bad_quaternion", "4" + GT_HEADER + "1000,1,2,3,2,0,0,0,0,0,0,0,0,0,0,0,0\n")

# --- vio_config: the configuration, then optionally "#cam0_calib_file\n" and cam0.yaml ---
write("vio_config", "vins_mono", """%YAML:1.0
model_type: PINHOLE
camera_name: camera
image_width: 752
image_height: 480
distortion_parameters: {k1: -0.28, k2: 0.07, p1: 0.0002, p2: 0.00002}
projection_parameters: {fx: 458.6, fy: 457.3, cx: 367.2, cy: 248.4}
extrinsicRotation: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [0, -1, 0, 1, 0, 0, 0, 0, 1]
extrinsicTranslation: {rows: 3, cols: 1, dt: d, data: [0.05, -0.02, 0.01]}
acc_n: 0.08
gyr_n: 0.004
acc_w: 0.00004
gyr_w: 2.0e-6
g_norm: 9.805
estimate_extrinsic: 1
estimate_td: 0
td: 0.0
max_cnt: 150
min_dist: 30
freq: 10
F_threshold: 1.0
equalize: 1
fisheye: 0
imu_topic: "/imu0"
output_path: "/tmp/out"
""")
write("vio_config", "kalibr_noise_and_depth", """accelerometer_noise_density: 2.0e-3
gyroscope_noise_density: 1.7e-4
accelerometer_random_walk: 3.0e-3
gyroscope_random_walk: 1.9e-5
variant: dr_orc_mdi
use_ordinal: false
depth_source: files
depth_folder: depth
depth_kind: metric
depth_png16_scale: 0.001
depth_mode: offline
depth_queue: 2
onnx_input_side: 518
window_size: 10
linear_solver: DENSE_SCHUR
alignment_min_correspondences: 8
max_bridge_s: 0.5
""")
write("vio_config", "vins_fusion_cam0_calib", """%YAML:1.0
imu: 1
num_of_cam: 1
cam0_calib: "cam0.yaml"
image_width: 752
image_height: 480
body_T_cam0: !!opencv-matrix
   rows: 4
   cols: 4
   dt: d
   data: [0, -1, 0, 0.05, 1, 0, 0, -0.02, 0, 0, 1, 0.01, 0, 0, 0, 1]
multiple_thread: 1
flow_back: 1
#cam0_calib_file
%YAML:1.0
---
model_type: PINHOLE
camera_name: camera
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
""")
write("vio_config", "kannala_brandt", """model_type: KANNALA_BRANDT
image_width: 640
image_height: 480
projection_parameters: {k2: 0.01, k3: -0.002, k4: 0.0003, k5: 0.0, mu: 300, mv: 300, u0: 320, v0: 240}
""")
write("vio_config", "empty", "")
write("vio_config", "errors_unknown_key_and_types", """max_cnt: 1.5
window_size: [1, 2]
no_such_key: 3
""")
write("vio_config", "not_a_map", "- a\n- b\n")
write("vio_config", "bad_yaml", "a: [1, 2\nb: {c: }\n")

# --- npy ---
def npy(descr, shape, data, major=1, fortran="False", raw_dict=None):
    if raw_dict is None:
        s = "(" + ", ".join(str(d) for d in shape) + ("," if len(shape) == 1 else "") + ")"
        raw_dict = "{'descr': '%s', 'fortran_order': %s, 'shape': %s, }" % (descr, fortran, s)
    prefix = 10 if major == 1 else 12
    header = raw_dict + " " * ((64 - (prefix + len(raw_dict) + 1) % 64) % 64) + "\n"
    length = struct.pack("<H", len(header)) if major == 1 else struct.pack("<I", len(header))
    return b"\x93NUMPY" + bytes([major, 0]) + length + header.encode() + data

write("npy", "f4_2x3", npy("<f4", (2, 3), struct.pack("<6f", 1, 2, 3, 4.5, 0, -1)))
write("npy", "f2_1x2", npy("<f2", (1, 2), struct.pack("<2e", 1.5, 0.25)))
write("npy", "f8_vector", npy("<f8", (3,), struct.pack("<3d", 1, 2, 3)))
write("npy", "i8_scalar", npy("<i8", (), struct.pack("<q", -7)))
write("npy", "f4_v2_header", npy("<f4", (1, 1), struct.pack("<f", 2.0), major=2))
write("npy", "f4_empty_rows", npy("<f4", (0, 5), b""))
write("npy", "f4_truncated", npy("<f4", (4, 4), b"\0" * 10))
write("npy", "fortran_true", npy("<f4", (1, 1), b"\0" * 4, fortran="True"))
write("npy", "big_endian", npy(">f4", (1, 1), b"\0" * 4))
write("npy", "double_quotes", npy(None, None, b"\0" * 8, raw_dict=
      '{"descr": "<f4", "fortran_order": False, "shape": (2, 1)}'))

# --- euroc_sensor_yaml ---
TBS = """T_BS:
  cols: 4
  rows: 4
  data: [0.0, -1.0, 0.0, -0.02,
         1.0, 0.0, 0.0, -0.06,
         0.0, 0.0, 1.0, 0.01,
         0.0, 0.0, 0.0, 1.0]
"""
write("euroc_sensor_yaml", "camera", "%YAML:1.0\n# General sensor definitions.\n"
      "sensor_type: camera\ncomment: test cam\n\n" + TBS + """
rate_hz: 20
resolution: [752, 480]
camera_model: pinhole
intrinsics: [458.654, 457.296, 367.215, 248.375] #fu, fv, cu, cv
distortion_model: radial-tangential
distortion_coefficients: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]
""")
write("euroc_sensor_yaml", "camera_equidistant", TBS + """rate_hz: 30
resolution: [640, 480]
camera_model: pinhole
intrinsics: [190.97, 190.97, 254.93, 256.89]
distortion_model: equidistant
distortion_coefficients: [0.0034, 0.0007, -0.0020, 0.0002]
""")
write("euroc_sensor_yaml", "imu", "%YAML:1.0\n#Default imu sensor yaml file\nsensor_type: imu\n"
      "comment: test imu\n\n" + TBS.replace("0.0, -1.0, 0.0, -0.02", "1.0, 0.0, 0.0, 0.0")
      .replace("1.0, 0.0, 0.0, -0.06", "0.0, 1.0, 0.0, 0.0") + """rate_hz: 200

gyroscope_noise_density: 1.6968e-04     # [ rad / s / sqrt(Hz) ]
gyroscope_random_walk: 1.9393e-05       # [ rad / s^2 / sqrt(Hz) ]
accelerometer_noise_density: 2.0000e-3  # [ m / s^2 / sqrt(Hz) ]
accelerometer_random_walk: 3.0000e-3    # [ m / s^3 / sqrt(Hz) ]
""")
write("euroc_sensor_yaml", "bad_tbs", "T_BS: {cols: 4, rows: 3, data: [1, 2]}\nrate_hz: x\n")
write("euroc_sensor_yaml", "flow_style", "{T_BS: {cols: 4, rows: 4, data: [1,0,0,0, 0,1,0,0, "
      "0,0,1,0, 0,0,0,1]}, rate_hz: 1e3, resolution: [1, 1], camera_model: pinhole, "
      "intrinsics: [1, 1, 0, 0], distortion_model: radtan, distortion_coefficients: [0,0,0,0], "
      "gyroscope_noise_density: 1, gyroscope_random_walk: 1, accelerometer_noise_density: 1, "
      "accelerometer_random_walk: 1}\n")
write("euroc_sensor_yaml", "not_a_map", "[1, 2, 3]\n")
write("euroc_sensor_yaml", "empty", "")

# --- png_depth ---
def png(width, height, bit_depth, color_type, raw_rows):
    def chunk(kind, body):
        return (struct.pack(">I", len(body)) + kind + body +
                struct.pack(">I", zlib.crc32(kind + body) & 0xffffffff))
    ihdr = struct.pack(">IIBBBBB", width, height, bit_depth, color_type, 0, 0, 0)
    raw = b"".join(b"\0" + r for r in raw_rows)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(raw)) +
            chunk(b"IEND", b""))

write("png_depth", "gray16_3x2", png(3, 2, 16, 0, [struct.pack(">3H", 0, 1000, 65535),
                                                   struct.pack(">3H", 1, 2, 3)]))
write("png_depth", "rgba8_float_bytes_2x1", png(2, 1, 8, 6, [struct.pack("<2f", 1.5, 2.0)]))
write("png_depth", "gray8_wrong_type", png(2, 2, 8, 0, [b"\1\2", b"\3\4"]))
write("png_depth", "truncated", png(3, 2, 16, 0, [b"\0" * 6, b"\0" * 6])[:40])
write("png_depth", "not_png", "P5\n2 2\n255\n\1\2\3\4")
# --- libFuzzer dictionaries (dict/<target>.dict): keywords the mutator splices in ---
def write_dict(target, words):
    d = os.path.join(HERE, "dict")
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, target + ".dict"), "w") as f:
        for w in words:
            escaped = "".join(chr(b) if 32 <= b < 127 and chr(b) not in '\\"' else "\\x%02X" % b
                              for b in w.encode("latin-1"))
            f.write('"%s"\n' % escaped)

NUMBERS = ["0", "-1", "1e300", "-1e300", "2147483648", "9223372036854775808", ".nan", ".inf",
           "1e-320", "0x10"]
with open(os.path.join(HERE, "..", "..", "examples", "vio", "vio_config.cpp")) as f:
    source = f.read()
vio_keys = sorted(set(re.findall(r'key == "([A-Za-z0-9_]+)"', source)) |
                  set(re.findall(r'^ +"([a-z0-9_]+)",', source, re.M)))
write_dict("vio_config", vio_keys + NUMBERS + [
    "#cam0_calib_file\n", "%YAML:1.0", "!!opencv-matrix", "data: [", "{k1: ", "PINHOLE",
    "KANNALA_BRANDT", "dr_orc_mdi", "files", "onnx", "true", "false"])
write_dict("euroc_sensor_yaml", [
    "T_BS", "cols", "rows", "data", "rate_hz", "resolution", "camera_model", "pinhole",
    "intrinsics", "distortion_model", "radial-tangential", "equidistant",
    "distortion_coefficients", "gyroscope_noise_density", "gyroscope_random_walk",
    "accelerometer_noise_density", "accelerometer_random_walk", "%YAML:1.0"] + NUMBERS)
write_dict("npy", ["\x93NUMPY", "'descr'", "'<f2'", "'<f4'", "'<f8'", "'<i8'", "'>f4'",
                   "'fortran_order'", "True", "False", "'shape'", "()", "(1,)",
                   "18446744073709551615", "4611686018427387904"])
write_dict("csv_table", ["#", ",", "\r\n", "1000", "9223372036854775807", "+", "-", "e308",
                         "nan", "inf", "1000.png"])

print("corpus written under", os.path.join(HERE, "corpus"), file=sys.stderr)
