#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
# Plots an `edgetrack sweep` folder (summary.csv): error per axis against the swept variable, and
# the detection rate. Usage: plot_sweep.py SWEEP_DIR [OUT_DIR]; writes PNG files.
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
        if axis in ("repeat", "random") or len(pts) < 2:
            continue
        fig, (ax1, ax2, ax3) = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
        for name, colour in (("x", "tab:red"), ("y", "tab:green"), ("z", "tab:blue")):
            ax1.plot(x, [err(r, f"rms_{name}_mm") for r in pts], "-o", ms=3, color=colour,
                     label=f"RMS {name}")
            ax1.plot(x, [err(r, f"max_{name}_mm") for r in pts], ":", color=colour,
                     label=f"max |{name}|")
        ax1.set_ylabel("position error (mm)")
        ax1.set_yscale("symlog", linthresh=1e-3)
        ax1.legend(ncol=3, fontsize=8)
        ax1.grid(True, alpha=0.3)
        for name, colour in (("roll", "tab:purple"), ("pitch", "tab:orange"), ("yaw", "tab:cyan")):
            ax2.plot(x, [err(r, f"rms_{name}_deg") for r in pts], "-o", ms=3, color=colour,
                     label=f"RMS {name}")
            ax2.plot(x, [err(r, f"max_{name}_deg") for r in pts], ":", color=colour,
                     label=f"max |{name}|")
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
        fig.suptitle(f"{title}: error against {axis}")
        fig.tight_layout()
        name = os.path.join(out, f"{title}-{axis}.png")
        fig.savefig(name, dpi=72)
        plt.close(fig)
        written.append(name)
    for name in written:
        print(f"wrote {name}")


if __name__ == "__main__":
    main()
