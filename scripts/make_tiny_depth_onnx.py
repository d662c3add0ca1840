#!/usr/bin/python3
"""Writes the tiny ONNX "depth network" that tests/depth/test_onnx_depth_provider.cpp runs.

Its output is a known function of its input, so the test can compute it in C++:
    c   = 0.30 R' - 0.20 G' + 0.50 B' + 1.0      (1x1 Conv over the normalized RGB channels)
    s   = softplus(c) = log(1 + exp(c))          (positive and monotone, like inverse depth)
    p   = 2x2 average pool, stride 2             (down-sample ...)
    out = Resize x2, linear, half_pixel          (... and up again, as a DPT head does)
Output shape (1, 1, H, W) for input (1, 3, H, W); H and W must be even (multiples of 14 are).
It uses only what OpenCV 4.6's importer needs spelled out (docs/depth.md, "What OpenCV 4.6 can
run"): an explicit Conv kernel_shape and an explicit coordinate_transformation_mode for the
linear Resize. Opset 13.

Also writes tiny_depth_bad_shape.onnx (three output channels) for the provider's shape check.

Usage: /usr/bin/python3 scripts/make_tiny_depth_onnx.py [output_dir]   (default tests/data)
Needs Debian's python3-onnx (apt-get install -y python3-onnx).
"""
import os
import sys

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

WEIGHTS = [0.30, -0.20, 0.50]  # per normalized R, G, B channel
BIAS = 1.0


def build(out_channels, name):
    w = np.zeros((out_channels, 3, 1, 1), dtype=np.float32)
    for o in range(out_channels):
        w[o, :, 0, 0] = WEIGHTS
    b = np.full((out_channels,), BIAS, dtype=np.float32)
    nodes = [
        helper.make_node("Conv", ["image", "w", "b"], ["c"], kernel_shape=[1, 1]),
        helper.make_node("Softplus", ["c"], ["s"]),
        helper.make_node("AveragePool", ["s"], ["p"], kernel_shape=[2, 2], strides=[2, 2]),
        helper.make_node("Resize", ["p", "", "scales"], ["depth"], mode="linear",
                         coordinate_transformation_mode="half_pixel"),
    ]
    inits = [numpy_helper.from_array(w, "w"), numpy_helper.from_array(b, "b"),
             numpy_helper.from_array(np.array([1, 1, 2, 2], dtype=np.float32), "scales")]
    graph = helper.make_graph(
        nodes, name,
        [helper.make_tensor_value_info("image", TensorProto.FLOAT, [1, 3, "height", "width"])],
        [helper.make_tensor_value_info("depth", TensorProto.FLOAT,
                                       [1, out_channels, "height", "width"])],
        inits)
    model = helper.make_model(graph, producer_name="mdevio make_tiny_depth_onnx.py",
                              opset_imports=[helper.make_opsetid("", 13)])
    model.ir_version = 7  # what onnx 1.12 writes for opset 13; OpenCV 4.6 reads it
    onnx.checker.check_model(model)
    return model


def main():
    out_dir = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        os.path.dirname(os.path.abspath(__file__)), "..", "tests", "data")
    os.makedirs(out_dir, exist_ok=True)
    for channels, file_name in ((1, "tiny_depth.onnx"), (3, "tiny_depth_bad_shape.onnx")):
        path = os.path.join(out_dir, file_name)
        onnx.save(build(channels, file_name[:-5]), path)
        print("wrote", os.path.normpath(path), os.path.getsize(path), "bytes")


if __name__ == "__main__":
    main()
