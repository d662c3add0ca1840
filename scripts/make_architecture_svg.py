#!/usr/bin/env python3
"""Writes docs/architecture.svg: the layers of MDE-VIO and the data flow of one frame.

Plain SVG from the standard library, so that the figure is a readable, diffable text file and
regenerating it needs nothing but python3. The boxes and arrows follow the code: CMake targets
and their link dependencies (*/CMakeLists.txt) and the per-frame loop of RunVio
(examples/vio/vio_runner.cpp); docs/architecture.md walks through it.

Usage: python3 scripts/make_architecture_svg.py [output.svg]
"""
import pathlib
import sys
from xml.sax.saxutils import escape

OUT = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else \
    pathlib.Path(__file__).resolve().parents[1] / "docs" / "architecture.svg"
W, H = 1510, 790
FONT = "DejaVu Sans, Arial, Helvetica, sans-serif"
MONO = "DejaVu Sans Mono, Consolas, monospace"

# Layer colours (fill, stroke); the legend and the CMake panel use the same ones.
LAYERS = {
    "factors": ("#ece1f7", "#7b4fb0"),
    "frontend": ("#dff2df", "#3c8c3c"),
    "depth": ("#fde7cf", "#c46d1a"),
    "backend": ("#dbe8f8", "#3b6fb0"),
    "datasets": ("#e8e8e8", "#666666"),
    "evaluation": ("#f8dcdc", "#b04040"),
    "programs": ("#fff4c2", "#a88a10"),
}
LEGEND = [
    ("factors", "factors: residuals (header-only)"),
    ("frontend", "frontend: cameras, KLT, DIFT"),
    ("depth", "depth: providers, worker, priors"),
    ("backend", "backend: initializer, smoother"),
    ("datasets", "datasets: readers, simulator"),
    ("evaluation", "evaluation: ATE, RPE"),
    ("programs", "examples: the VIO program"),
]

out = []


def text(x, y, s, size=12.5, weight="normal", family=FONT, anchor="start", style="normal",
         fill="#1a1a1a", halo=False):
    extra = ' stroke="#ffffff" stroke-width="4" paint-order="stroke"' if halo else ""
    out.append(f'<text x="{x}" y="{y}" font-family="{family}" font-size="{size}" '
               f'font-weight="{weight}" font-style="{style}" text-anchor="{anchor}" '
               f'fill="{fill}"{extra}>{escape(s)}</text>')


def box(x, y, w, h, layer, title, sub, lines):
    fill, stroke = LAYERS[layer]
    out.append(f'<rect x="{x}" y="{y}" width="{w}" height="{h}" rx="7" fill="{fill}" '
               f'stroke="{stroke}" stroke-width="1.6"/>')
    text(x + 10, y + 20, title, size=14.5, weight="bold")
    text(x + 10, y + 36, sub, size=11, family=MONO, fill=stroke)
    for i, line in enumerate(lines):
        text(x + 10, y + 55 + 16 * i, line)


def group(x, y, w, h, label, stroke="#888888", fill="none"):
    out.append(f'<rect x="{x}" y="{y}" width="{w}" height="{h}" rx="10" fill="{fill}" '
               f'stroke="{stroke}" stroke-width="1.3" stroke-dasharray="6 4"/>')
    text(x + 10, y + 17, label, size=12, weight="bold", fill="#555555")


def arrow(points, label=None, at=None, dashed=False, color="#333333", anchor="middle"):
    d = " ".join(f"{'M' if i == 0 else 'L'}{px},{py}" for i, (px, py) in enumerate(points))
    dash = ' stroke-dasharray="5 4"' if dashed else ""
    out.append(f'<path d="{d}" fill="none" stroke="{color}" stroke-width="1.8"{dash} '
               f'marker-end="url(#head)"/>')
    if label:
        lx, ly = at
        for i, part in enumerate(label.split("\n")):
            text(lx, ly + 14 * i, part, size=11.5, style="italic", anchor=anchor, halo=True)


def node(cx, cy, label, layer, w=112):
    fill, stroke = LAYERS[layer]
    out.append(f'<rect x="{cx - w / 2}" y="{cy - 14}" width="{w}" height="28" rx="5" '
               f'fill="{fill}" stroke="{stroke}" stroke-width="1.3"/>')
    text(cx, cy + 4, label, size=11, family=MONO, anchor="middle")


def edge(a, b):
    (ax, ay), (bx, by) = a, b
    out.append(f'<path d="M{ax},{ay + 14} L{bx},{by - 16}" stroke="#555555" stroke-width="1.2" '
               f'fill="none" marker-end="url(#small)"/>')


out.append(f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" '
           f'viewBox="0 0 {W} {H}">')
out.append('<defs>'
           '<marker id="head" viewBox="0 0 10 10" refX="9" refY="5" markerWidth="8" '
           'markerHeight="8" orient="auto-start-reverse"><path d="M0,0 L10,5 L0,10 z" '
           'fill="#333333"/></marker>'
           '<marker id="small" viewBox="0 0 10 10" refX="9" refY="5" markerWidth="6" '
           'markerHeight="6" orient="auto"><path d="M0,0 L10,5 L0,10 z" fill="#555555"/>'
           '</marker></defs>')
out.append(f'<rect width="{W}" height="{H}" fill="#ffffff"/>')
text(20, 32, "MDE-VIO: layers and the data flow of one frame", size=19, weight="bold")
text(20, 52, "boxes: classes (bold) and their CMake target; arrows: what one frame carries "
     "from image and IMU to the trajectory", size=12.5, fill="#444444")

# --- inputs ---
box(20, 100, 240, 100, "datasets", "Dataset readers", "mdevio::datasets",
    ["ReadEuroc, ReadTartanAir,", "ReadM3ed -> datasets::Sequence"])
box(20, 235, 240, 115, "datasets", "Simulator", "mdevio::simulator",
    ["MakeSuiteScenario (presets)", "-> SimulatedSequence: renders", "image + GT depth per frame"])

# --- the program's own parts (examples/vio) ---
group(285, 68, 270, 355, "mdevio::vio_app (examples/vio)", stroke=LAYERS["programs"][1])
box(300, 100, 240, 130, "programs", "VioInput", "vio_input.cpp",
    ["images on demand; IMU samples", "in the IMU frame; T_i_c, IMU", "noise; ground truth (body)",
     "sim: GT depth for sim_*"])
box(300, 275, 240, 130, "programs", "LoadVioConfig", "vio_config.cpp",
    ["YAML (VINS-Mono keys) -> options", "of tracker, estimator,", "initializer, depth source;",
     "variant switches"])

# --- per-frame path ---
box(600, 70, 270, 120, "frontend", "KltTracker (KLT + DIFT)", "mdevio::frontend",
    ["CLAHE, LK (gyro-predicted), F-RANSAC,", "Shi-Tomasi; DiftComposer (DIFT)",
     "-> FeatureFrame: ids, points, speeds"])
box(600, 255, 270, 125, "depth", "DepthWorker + provider", "mdevio::depth, ::depth_providers",
    ["own thread; offline | live | sync", "Onnx / File / SimulatedDepthProvider",
     "-> DepthPrediction (map, kind, t_ns)"])
box(930, 135, 292, 150, "backend", "SlidingWindowEstimator", "mdevio::backend",
    ["ProcessImu, AddDepthMap, ProcessFrame", "FeatureManager: keyframes, triangulation",
     "one ceres::Problem across frames:", "solve, outliers, failure detection,",
     "IMU bridge, re-initialization"])

group(585, 450, 640, 280, "used inside SlidingWindowEstimator::ProcessFrame")
box(600, 480, 300, 105, "backend", "VisualInertialInitializer", "mdevio::backend_init",
    ["SfM: five-point, PnP, bundle adjustment", "gyro bias, gravity, velocities, scale"])
box(915, 480, 295, 105, "depth", "Depth priors (paper 3.3-3.6)", "mdevio::depth",
    ["AffineAlignment (s, t), GateWeight,", "MDI, SelectOrdinalPairs"])
box(600, 605, 300, 115, "factors", "Factors (header-only)", "mdevio::factors (Eigen + Ceres)",
    ["ImuFactor, ReprojectionFactor (Td),", "DepthPriorFactor, OrdinalHingeFactor,",
     "PoseManifold"])
box(915, 605, 295, 115, "factors", "Marginalizer", "mdevio::factors (marginalization.h)",
    ["Schur complement when the window", "slides -> MarginalizationPriorFactor"])

# --- outputs ---
box(1262, 135, 236, 105, "programs", "traj.txt, timing.txt", "vio_runner.cpp",
    ["TUM: t x y z qx qy qz qw (body)", "per-frame timing and counts"])
box(1262, 310, 236, 135, "evaluation", "mdevio_eval", "mdevio::evaluation",
    ["associate, align (SE3 / Sim3),", "ATE, RPE", "scripts/batch.py: many runs",
     "scripts/plot_trajectory.py"])

# --- data flow ---
arrow([(260, 150), (300, 150)])
arrow([(260, 285), (280, 285), (280, 205), (300, 205)])
arrow([(540, 120), (600, 120)], "image k,\ngyro R", (570, 94))
arrow([(540, 185), (570, 185), (570, 305), (600, 305)], "image k, t_k\n(Submit)", (588, 232),
      anchor="start")
arrow([(540, 215), (560, 215), (560, 432), (1040, 432), (1040, 285)],
      "IMU samples (ProcessImu), all of them in time order", (800, 426))
arrow([(870, 125), (930, 165)], "FeatureFrame\n(ProcessFrame)", (878, 97), anchor="start")
arrow([(870, 325), (930, 255)], "DepthPrediction\n(AddDepthMap)", (878, 352), anchor="start")
arrow([(740, 255), (740, 190)], "newest map (DIFT)", (748, 227), anchor="start")
arrow([(1222, 190), (1262, 190)], "T_w_b", (1242, 181))
arrow([(1380, 240), (1380, 310)], "+ gt.txt\n(--gt-out)", (1390, 268), anchor="start")
arrow([(1100, 285), (1100, 450)], "before, during and\nafter each solve", (1108, 362),
      anchor="start")

# --- CMake targets and their link dependencies ---
group(20, 455, 545, 320, "CMake targets (arrow: links to; links implied by another are left out)")
pos = {
    "programs": (210, 500), "mdevio_eval": (470, 500),
    "vio_app": (210, 560),
    "backend": (140, 620), "depth_providers": (310, 620),
    "backend_init": (85, 680), "depth": (220, 680), "simulator": (355, 680),
    "factors": (85, 740), "frontend": (220, 740), "datasets": (355, 740), "evaluation": (470, 740),
}
layer_of = {"programs": "programs", "mdevio_eval": "evaluation", "vio_app": "programs",
            "backend": "backend", "backend_init": "backend", "depth_providers": "depth",
            "depth": "depth", "simulator": "datasets", "factors": "factors",
            "frontend": "frontend", "datasets": "datasets", "evaluation": "evaluation"}
for a, b in [("programs", "vio_app"), ("vio_app", "backend"), ("vio_app", "depth_providers"),
             ("backend", "backend_init"), ("backend", "depth"), ("depth_providers", "depth"),
             ("depth_providers", "simulator"), ("backend_init", "factors"), ("depth", "frontend"),
             ("depth", "factors"), ("simulator", "datasets"), ("mdevio_eval", "evaluation")]:
    edge(pos[a], pos[b])
for name, (cx, cy) in pos.items():
    label = "mdevio_vio, mdevio_<variant>" if name == "programs" else name
    node(cx, cy, label, layer_of[name], w=210 if name == "programs" else 112)

# --- legend ---
text(1260, 485, "Layers", size=14, weight="bold")
for i, (layer, label) in enumerate(LEGEND):
    fill, stroke = LAYERS[layer]
    y = 500 + 26 * i
    out.append(f'<rect x="1260" y="{y}" width="22" height="16" rx="3" fill="{fill}" '
               f'stroke="{stroke}" stroke-width="1.3"/>')
    text(1290, y + 13, label, size=11.5)
text(1260, 700, "dashed frames: groups, not classes", size=11.5, fill="#555555")

out.append("</svg>")
OUT.write_text("\n".join(out) + "\n")
print(f"wrote {OUT}")
