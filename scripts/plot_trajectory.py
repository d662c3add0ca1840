#!/usr/bin/env python3
"""Plot a ground-truth and an estimated trajectory: top view and position error over time.

    python3 scripts/plot_trajectory.py --gt gt.txt --est est.txt --out plot.png [--align sim3]

Both files are TUM ("t tx ty tz qx qy qz qw", '#' comments); --gt-format euroc reads an EuRoC
state_groundtruth_estimate0/data.csv instead. Poses are associated by nearest timestamp (at most
--t-max-diff s apart, one to one) and the estimate is aligned here with the closed-form Umeyama
solution: sim3 (default, the paper's ATE), se3, or none. For the tool's own alignment (including
posyaw), write the aligned estimate with `mdevio_eval --save-aligned est_aligned.txt --save-gt
gt_assoc.txt` and plot those with --align none.

Needs numpy and matplotlib (Debian: python3-matplotlib; run with /usr/bin/python3 if another
python3 comes first on PATH).
"""

import argparse
import sys

try:
    import numpy as np
    import matplotlib

    matplotlib.use("Agg")  # files only, no display needed
    import matplotlib.pyplot as plt
except ImportError as exc:  # pragma: no cover - environment problem, not a code path
    sys.exit(f"plot_trajectory.py: {exc}; install python3-matplotlib (Debian) and run with "
             "/usr/bin/python3")


class InputError(Exception):
    pass


def read_rows(path, sep, min_cols, exact):
    rows = []
    try:
        with open(path, encoding="utf-8") as f:
            for line_no, line in enumerate(f, start=1):
                s = line.strip()
                if not s or s.startswith("#"):
                    continue
                fields = [x for x in (s.split(",") if sep == "," else s.replace(",", " ").split())]
                fields = [x.strip() for x in fields]
                if (exact and len(fields) != min_cols) or len(fields) < min_cols:
                    raise InputError(f"{path}:{line_no}: expected {min_cols} columns, "
                                     f"found {len(fields)}")
                try:
                    values = [float(x) for x in fields[:min_cols]]
                except ValueError:
                    raise InputError(f"{path}:{line_no}: non-numeric field in '{s}'") from None
                if not all(np.isfinite(values)):
                    raise InputError(f"{path}:{line_no}: non-finite value")
                if rows and values[0] <= rows[-1][0]:
                    raise InputError(f"{path}:{line_no}: timestamp not increasing")
                rows.append(values)
    except OSError as exc:
        raise InputError(f"{path}: cannot open file ({exc.strerror})") from None
    if not rows:
        raise InputError(f"{path}: no poses in file")
    return np.array(rows)


def read_trajectory(path, fmt):
    """Returns (t [s], positions Nx3)."""
    if fmt == "tum":
        rows = read_rows(path, " ", 8, exact=True)
        return rows[:, 0], rows[:, 1:4]
    rows = read_rows(path, ",", 8, exact=False)  # EuRoC: ns, p, q(w x y z), ...
    return rows[:, 0] * 1e-9, rows[:, 1:4]


def associate(t_gt, t_est, max_diff):
    """Nearest neighbour, one to one; returns index arrays (gt, est)."""
    idx = np.clip(np.searchsorted(t_gt, t_est), 1, len(t_gt) - 1)
    left_closer = np.abs(t_est - t_gt[idx - 1]) <= np.abs(t_gt[idx] - t_est)
    nearest = np.where(left_closer, idx - 1, idx)
    dt = np.abs(t_gt[nearest] - t_est)
    best = {}
    for e in np.nonzero(dt <= max_diff)[0]:
        g = nearest[e]
        if g not in best or dt[e] < dt[best[g]]:
            best[g] = e
    g_idx = np.array(sorted(best), dtype=int)
    return g_idx, np.array([best[g] for g in g_idx], dtype=int)


def umeyama(src, dst, with_scale):
    """s, R, t minimising sum |dst - (s R src + t)|^2 (Umeyama 1991)."""
    mu_s, mu_d = src.mean(axis=0), dst.mean(axis=0)
    a, b = src - mu_s, dst - mu_d
    cov = b.T @ a / len(src)
    U, D, Vt = np.linalg.svd(cov)
    S = np.eye(3)
    if np.linalg.det(U) * np.linalg.det(Vt) < 0:
        S[2, 2] = -1.0
    R = U @ S @ Vt
    var_s = (a ** 2).sum() / len(src)
    s = float(np.trace(np.diag(D) @ S) / var_s) if with_scale else 1.0
    return s, R, mu_d - s * R @ mu_s


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--gt", required=True, help="ground truth (TUM, or EuRoC csv)")
    parser.add_argument("--est", required=True, help="estimate (TUM)")
    parser.add_argument("--out", required=True, help="output PNG")
    parser.add_argument("--gt-format", choices=["tum", "euroc"], default="tum")
    parser.add_argument("--align", choices=["sim3", "se3", "none"], default="sim3")
    parser.add_argument("--t-max-diff", type=float, default=0.01,
                        help="max timestamp difference for association [s]")
    parser.add_argument("--title", default=None)
    args = parser.parse_args()

    try:
        t_gt, p_gt = read_trajectory(args.gt, args.gt_format)
        t_est, p_est = read_trajectory(args.est, "tum")
        g, e = associate(t_gt, t_est, args.t_max_diff)
        if len(g) < 3:
            raise InputError(f"only {len(g)} poses of {args.est} are within {args.t_max_diff} s "
                             f"of a pose of {args.gt}")
    except InputError as exc:
        sys.exit(f"plot_trajectory.py: error: {exc}")

    s, R, t = 1.0, np.eye(3), np.zeros(3)
    if args.align != "none":
        s, R, t = umeyama(p_est[e], p_gt[g], with_scale=args.align == "sim3")
    p_aligned = (s * (R @ p_est.T)).T + t
    err = np.linalg.norm(p_gt[g] - p_aligned[e], axis=1)
    rmse = float(np.sqrt(np.mean(err ** 2)))

    fig, (ax_top, ax_err) = plt.subplots(1, 2, figsize=(13, 5.5),
                                         gridspec_kw={"width_ratios": [1.1, 1]})
    ax_top.plot(p_gt[:, 0], p_gt[:, 1], "k-", lw=1.2, label="ground truth")
    ax_top.plot(p_aligned[e, 0], p_aligned[e, 1], "-", color="tab:red", lw=1.0,
                label=f"estimate ({args.align} aligned)")
    ax_top.plot(p_gt[g[0], 0], p_gt[g[0], 1], "go", ms=6, label="start")
    ax_top.set_xlabel("x [m]")
    ax_top.set_ylabel("y [m]")
    ax_top.set_aspect("equal", adjustable="datalim")
    ax_top.grid(True, alpha=0.3)
    ax_top.legend(loc="best", fontsize=9)
    ax_top.set_title("top view")

    t0 = t_gt[g[0]]
    ax_err.plot(t_gt[g] - t0, err, "-", color="tab:blue", lw=1.0)
    ax_err.axhline(rmse, color="tab:red", ls="--", lw=1.0, label=f"RMSE {rmse:.3f} m")
    ax_err.set_xlabel("time since first associated pose [s]")
    ax_err.set_ylabel("position error [m]")
    ax_err.grid(True, alpha=0.3)
    ax_err.legend(loc="best", fontsize=9)
    ax_err.set_title(f"ATE over time ({len(g)} poses, scale {s:.4f})")

    fig.suptitle(args.title or f"{args.est} vs {args.gt}", fontsize=10)
    fig.tight_layout()
    try:
        fig.savefig(args.out, dpi=110)
    except OSError as exc:
        sys.exit(f"plot_trajectory.py: error: {args.out}: cannot write ({exc.strerror})")
    print(f"{args.out}: {len(g)} associated poses, ATE RMSE {rmse:.4f} m ({args.align})")


if __name__ == "__main__":
    main()
