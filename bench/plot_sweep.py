#!/usr/bin/python3
"""Plots the speed-accuracy sweep: cost per 60 Hz frame against each error measure, one curve per ring size
(the iterations x rings grid; labels are iteration counts). usage: plot_sweep.py sweep.csv sweep.png"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")  # headless
import matplotlib.pyplot as plt

rows = [r for r in csv.DictReader(line for line in open(sys.argv[1]) if not line.startswith("#"))]
grid = [r for r in rows if r["axis"] == "grid"]
measures = [
    ("sag_error", "cantilever tip sag error / length"),
    ("trajectory_rms_m", "drop-and-bounce RMS error (m)"),
    ("volume_drift", "max volume drift |V/V0 - 1|"),
    ("momentum_drift", "free-flight momentum drift (relative)"),
    ("fracture_time_error_s", "time-to-fracture error (s)"),
    ("roughness", "crack roughness / bar radius"),
]
fig, axes = plt.subplots(2, 3, figsize=(15, 8.5))
for ax, (key, label) in zip(axes.flat, measures):
    for rings in sorted({int(r["rings"]) for r in grid}):
        pts = sorted(
            (int(r["iterations"]), float(r["frame_ms"]), float(r[key]))
            for r in grid
            if int(r["rings"]) == rings and float(r[key]) >= 0
        )
        if not pts:
            continue
        ax.plot([p[2] for p in pts], [p[1] for p in pts], "o-", label=f"{rings}-ring")
        for it, cost, err in pts:
            ax.annotate(str(it), (err, cost), fontsize=7, xytext=(3, 3), textcoords="offset points")
    others = [r for r in rows if r["axis"] != "grid" and float(r[key]) >= 0]
    for r in others:
        tag = {"dt": f"dt 1/{round(1 / float(r['dt']))}", "rotation": "svd", "threads": "2 thr",
               "preset": f"x{r.get('substeps', '1')} sub (preset)"}[r["axis"]]
        ax.plot(float(r[key]), float(r["frame_ms"]), "kx")
        ax.annotate(f"{r['iterations']}it {r['rings']}r {tag}", (float(r[key]), float(r["frame_ms"])), fontsize=6,
                    xytext=(3, -8), textcoords="offset points", color="0.3")
    ax.set_xlabel(label)
    ax.set_ylabel("cost per 60 Hz frame (ms), dumbbell pull")
    ax.set_yscale("log")
    positive = [float(r[key]) for r in rows if float(r[key]) > 0]
    if positive and max(positive) / min(positive) > 30:
        ax.set_xscale("log")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
fig.suptitle("cleave speed-accuracy sweep (labels: iterations; x: one-axis variations)")
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=110)
print("wrote", sys.argv[2])
