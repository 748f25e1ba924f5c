#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
# Plots an `edgetrack sweep` folder (summary.csv, samples.csv): error per axis against the swept
# variable and the detection rate; for tags the ambiguity and the total angular error (where a
# flip to the other IPPE solution would show); for sequences (cube-turn) the error frame by frame
# with the lost frames; for empty frames (tag-false) the false detections. Usage:
# plot_sweep.py SWEEP_DIR [OUT_DIR]; writes PNG files.
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")  # no display here, and none needed
import matplotlib.pyplot as plt  # noqa: E402


def load(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def err(r, key):
    # A point without a pose has no error: leave a gap rather than plot a perfect zero.
    return float(r[key]) if int(r["found"]) - int(r["flipped"]) > 0 else float("nan")


def num(r, key, default=0.0):
    v = r.get(key, "")
    return float(v) if v not in ("", None) else default


def save(fig, suptitle, name, written):
    fig.suptitle(suptitle)
    fig.tight_layout()
    fig.savefig(name, dpi=72)
    plt.close(fig)
    written.append(name)


def plot_sequences(src, out, title, written):
    # Sequences: samples sharing a lane, in order; one figure per swept axis.
    path = os.path.join(src, "samples.csv")
    if not os.path.exists(path):
        return
    rows = load(path)
    lanes = {}
    for r in rows:
        if "lane" in r and r["lane"] != "":
            lanes.setdefault(r["lane"], []).append(r)
    seqs = [v for v in lanes.values() if len(v) > 1]
    if not seqs:
        return
    for seq in seqs:
        axis = seq[0]["varied"]
        x = [float(r["value"]) for r in seq]
        fig, (ax1, ax2, ax3) = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
        found = [r["found"] == "1" for r in seq]
        pos = [num(r, "err_pos_mm", float("nan")) if f else float("nan")
               for r, f in zip(seq, found)]
        ang = [num(r, "err_angle_deg", float("nan")) if f else float("nan")
               for r, f in zip(seq, found)]
        ax1.plot(x, pos, "-", color="tab:blue", label="|position error|")
        ax1.set_ylabel("position error (mm)")
        ax1.grid(True, alpha=0.3)
        ax2.plot(x, ang, "-", color="tab:orange", label="orientation error")
        ax2.set_ylabel("angular error (deg)")
        ax2.grid(True, alpha=0.3)
        lost = [xx for xx, f in zip(x, found) if not f]
        for ax in (ax1, ax2):
            for xx in lost:
                ax.axvline(xx, color="tab:red", alpha=0.4, lw=1)
        ax3.plot(x, [num(r, "tag_count") for r in seq], "-", color="black", label="tags used")
        ax3.plot(x, [2 + 0.8 * num(r, "tracked") for r in seq], ".", ms=2, color="tab:green",
                 label="tracked (2.8) / full detection (2.0)")
        ax3.set_ylabel("tags")
        ax3.set_xlabel(f"{axis} (deg)")
        ax3.grid(True, alpha=0.3)
        ax3.legend(fontsize=8)
        lane = seq[0]["lane"]
        save(fig, f"{title}: sequence over {axis}, lane {lane} ({len(lost)} lost of {len(seq)}, "
             "red lines)", os.path.join(out, f"{title}-sequence-{axis}-{lane}.png"), written)


def plot_empty(rows, out, title, written):
    pts = [r for r in rows if r["axis"] == "empty"]
    if not pts:
        return
    names = {0: "blank", 1: "noise", 2: "clutter"}
    labels = [names.get(int(float(r["value"])), r["value"]) for r in pts]
    fig, ax = plt.subplots(figsize=(7, 4))
    xs = range(len(pts))
    width = 0.2
    series = (("false_posed_0", "first family, posed"), ("false_raw_0", "first family, raw"),
              ("false_posed_1", "second family, posed"), ("false_raw_1", "second family, raw"))
    for k, (key, label) in enumerate(series):
        ax.bar([x + (k - 1.5) * width for x in xs], [num(r, key) for r in pts], width,
               label=label)
    ax.set_xticks(list(xs))
    ax.set_xticklabels([f"{lab} ({r['samples']} frames)" for lab, r in zip(labels, pts)])
    ax.set_ylabel("false detections")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3, axis="y")
    save(fig, f"{title}: false detections on frames without a tag",
         os.path.join(out, f"{title}-false.png"), written)


def plot_view_angles(src, out, title, written):
    """Detection and angular error against the view angle (samples.csv's view_angle_deg): how
    steep a view is found, whatever mix of tilt and screen position made it."""
    path = os.path.join(src, "samples.csv")
    if not os.path.exists(path):
        return
    rows = [r for r in load(path) if r.get("view_angle_deg", "") != ""]
    if not rows:
        return
    angles = [float(r["view_angle_deg"]) for r in rows]
    if max(angles) - min(angles) < 10:
        return
    step = 5
    bins = {}
    for r, a in zip(rows, angles):
        b = bins.setdefault(int(a // step), [0, 0, []])
        b[0] += 1
        if r["found"] == "1":
            b[1] += 1
            b[2].append(float(r["err_angle_deg"]))
    keys = sorted(bins)
    centres = [step * k + step / 2 for k in keys]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ax1.plot(centres, [100 * bins[k][1] / bins[k][0] for k in keys], "-o", ms=3, color="black")
    ax1.axvline(90, color="grey", ls=":", lw=1)
    ax1.set_ylabel("found (%)")
    ax1.set_ylim(-5, 105)
    ax1.grid(True, alpha=0.3)
    found = [(c, bins[k][2]) for c, k in zip(centres, keys) if bins[k][2]]
    ax2.plot([c for c, _ in found], [max(e) for _, e in found], ":", color="tab:red",
             label="max total angle")
    ax2.plot([c for c, _ in found], [(sum(x * x for x in e) / len(e)) ** 0.5 for _, e in found],
             "-o", ms=3, color="tab:red", label="RMS total angle")
    ax2.set_yscale("symlog", linthresh=1e-3)
    ax2.set_ylabel("angular error (deg)")
    ax2.set_xlabel("view angle: line of sight to the board's normal (deg; past 90 from behind)")
    ax2.grid(True, alpha=0.3)
    ax2.legend(fontsize=8)
    save(fig, f"{title}: against the view angle ({step} degree bins)",
         os.path.join(out, f"{title}-view-angle.png"), written)


def main():
    if len(sys.argv) < 2:
        sys.exit("usage: plot_sweep.py SWEEP_DIR [OUT_DIR]")
    src = sys.argv[1]
    out = sys.argv[2] if len(sys.argv) > 2 else src
    os.makedirs(out, exist_ok=True)
    rows = load(os.path.join(src, "summary.csv"))
    title = os.path.basename(os.path.normpath(src))
    axes = sorted({r["axis"] for r in rows})
    written = []
    for axis in axes:
        pts = [r for r in rows if r["axis"] == axis]
        pts.sort(key=lambda r: float(r["value"]))
        x = [float(r["value"]) for r in pts]
        unit = "m" if axis == "distance" else "deg"
        if axis in ("repeat", "random", "empty") or len(pts) < 2:
            continue
        tags = any(num(r, "max_ambiguity") > 0 for r in pts)
        if tags:
            fig, (ax1, ax2, ax3, ax4) = plt.subplots(4, 1, figsize=(8, 12), sharex=True)
        else:
            fig, (ax1, ax2, ax3) = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
        for name, colour in (("x", "tab:red"), ("y", "tab:green"), ("z", "tab:blue")):
            ax1.plot(x, [err(r, f"rms_{name}_mm") for r in pts], "-o", ms=3, color=colour,
                     label=f"RMS {name}")
            ax1.plot(x, [err(r, f"max_{name}_mm") for r in pts], ":", color=colour,
                     label=f"max |{name}|")
        if "rms_range_mm" in pts[0]:
            # The same error along the line of sight and across it: a single camera's
            # position error is nearly all range, which shows in x and y at the frame's edges.
            ax1.plot(x, [err(r, "rms_range_mm") for r in pts], "--", color="black",
                     label="RMS along sight")
            ax1.plot(x, [err(r, "rms_lateral_mm") for r in pts], "--", color="grey",
                     label="RMS across sight")
        if any(num(r, "with_bound") > 0 for r in pts):
            # The Cramer-Rao bound: the least RMS error any unbiased tracker could have on x
            # and along the line of sight from these frames (testbed/pose_bound.h).
            def bound(r, key):
                return num(r, key) if num(r, "with_bound") > 0 else float("nan")

            ax1.plot(x, [bound(r, "bound_x_mm") for r in pts], "-", lw=3, alpha=0.35,
                     color="tab:red", label="bound x")
            ax1.plot(x, [bound(r, "bound_range_mm") for r in pts], "-", lw=3, alpha=0.35,
                     color="black", label="bound along sight")
        ax1.set_ylabel("position error (mm)")
        ax1.set_yscale("symlog", linthresh=1e-3)
        ax1.legend(ncol=3, fontsize=8)
        ax1.grid(True, alpha=0.3)
        for name, colour in (("roll", "tab:purple"), ("pitch", "tab:orange"), ("yaw", "tab:cyan")):
            ax2.plot(x, [err(r, f"rms_{name}_deg") for r in pts], "-o", ms=3, color=colour,
                     label=f"RMS {name}")
            ax2.plot(x, [err(r, f"max_{name}_deg") for r in pts], ":", color=colour,
                     label=f"max |{name}|")
        if tags:
            # The other IPPE solution of a tag would show here as an error of about twice the
            # tilt: the total angle of the worst sample at each point.
            ax2.plot(x, [err(r, "max_angle_deg") for r in pts], "-", color="black", lw=1,
                     label="max total angle")
        ax2.set_ylabel("angular error (deg)")
        ax2.set_yscale("symlog", linthresh=1e-3)
        ax2.legend(ncol=3, fontsize=8)
        ax2.grid(True, alpha=0.3)
        ax3.plot(x, [100 * float(r["detection_rate"]) for r in pts], "-o", ms=3, color="black",
                 label="found")
        flipped = [int(r["flipped"]) for r in pts]
        if any(flipped):
            ax3.bar(x, flipped, color="tab:red", label="flipped (count)")
        ax3.set_ylabel("board found (%)")
        ax3.set_ylim(-5, 105)
        ax3.set_xlabel(f"{axis} ({unit})")
        ax3.grid(True, alpha=0.3)
        ax3.legend(fontsize=8)
        if tags:
            ax3.set_xlabel("")
            ax4.plot(x, [num(r, "mean_ambiguity") for r in pts], "-o", ms=3, color="tab:brown",
                     label="ambiguity, mean")
            ax4.plot(x, [num(r, "max_ambiguity") for r in pts], ":", color="tab:brown",
                     label="ambiguity, max")
            n = [max(1, int(r["found"])) for r in pts]
            ax4.plot(x, [int(num(r, "ambiguous")) / k for r, k in zip(pts, n)], "-",
                     color="tab:red", label="flagged ambiguous (fraction)")
            ax4.set_ylabel("ambiguity (0..1)")
            ax4.set_ylim(-0.05, 1.05)
            ax4.set_xlabel(f"{axis} ({unit})")
            ax4.grid(True, alpha=0.3)
            ax4.legend(fontsize=8)
        save(fig, f"{title}: error against {axis}", os.path.join(out, f"{title}-{axis}.png"),
             written)
    plot_sequences(src, out, title, written)
    plot_empty(rows, out, title, written)
    plot_view_angles(src, out, title, written)
    for name in written:
        print(f"wrote {name}")


if __name__ == "__main__":
    main()
