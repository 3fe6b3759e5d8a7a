#!/usr/bin/python3
"""Plots stiffness per millisecond: the pinned dumbbell's sag against the step's cost relative to the
btSoftBody 30-iteration step of the same run, for cleave (one curve per ring size and kind: iterations
with one substep, substeps of one pass, substeps of two passes), btSoftBody by iterations, and Jolt's
three points from issue 31 (fixed). usage: plot_stiffness.py stiffness.csv stiffness.png"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")  # headless
import matplotlib.pyplot as plt

JOLT = [(30, 0.0032, 2.53), (5, 0.107, 0.42), (3, 0.266, 0.26)]  # iterations, sag (m), x btSoftBody-30

rows = [r for r in csv.DictReader(line for line in open(sys.argv[1]) if not line.startswith("#"))]
fig, ax = plt.subplots(figsize=(10, 7))
colours = {1: "tab:blue", 2: "tab:orange", 3: "tab:green", 5: "tab:purple"}
kinds = [
    ("iterations, 1 substep", lambda r: r["substeps"] == "1", "o--", "iterations"),
    ("substeps x 1 pass", lambda r: r["iterations"] == "1" and r["substeps"] != "1", "s-", "substeps"),
    ("substeps x 2 passes", lambda r: r["iterations"] == "2" and r["substeps"] != "1", "^:", "substeps"),
]
cleave = [r for r in rows if r["solver"] == "cleave" and r["rotation"] == "warm-newton"]
for rings in sorted({int(r["rings"]) for r in cleave}):
    for name, pick, style, label in kinds:
        pts = sorted(  # in the order of the varied count, so each line reads along its parameter
            ((float(r["ratio"]), float(r["sag_m"]), r[label])
             for r in cleave
             if int(r["rings"]) == rings and pick(r) and float(r["sag_m"]) > 0),
            key=lambda p: int(p[2]),
        )
        if not pts:
            continue
        ax.plot([p[0] for p in pts], [p[1] for p in pts], style, color=colours.get(rings, "k"), ms=5,
                label=f"cleave {rings}-ring, {name}")
        for x, y, n in pts:
            ax.annotate(n, (x, y), fontsize=6, xytext=(3, 2), textcoords="offset points", color=colours.get(rings, "k"))
quat = sorted(
    (float(r["ratio"]), float(r["sag_m"]), r["rings"] + "r" + r["substeps"])
    for r in rows
    if r["solver"] == "cleave" and r["rotation"] == "warm-quaternion-1"
)
if quat:
    ax.plot([p[0] for p in quat], [p[1] for p in quat], "x", color="k", label="substeps x 1 pass, 1 quaternion step")
soft = sorted((float(r["ratio"]), float(r["sag_m"]), r["iterations"]) for r in rows if r["solver"] == "btSoftBody")
ax.plot([p[0] for p in soft], [p[1] for p in soft], "D-", color="0.4", label="btSoftBody, iterations")
for x, y, n in soft:
    ax.annotate(n, (x, y), fontsize=6, xytext=(3, -8), textcoords="offset points", color="0.3")
ax.plot([j[2] for j in JOLT], [j[1] for j in JOLT], "*", color="tab:red", ms=14, label="Jolt 5.5.1 (issue 31, fixed)")
for it, sag, ratio in JOLT:
    ax.annotate(f"Jolt {it}", (ratio, sag), fontsize=8, xytext=(6, 0), textcoords="offset points", color="tab:red")
ax.set_xscale("log")
ax.set_yscale("log")
ax.set_xlabel("step cost / btSoftBody 30-iteration step of the same run (1 thread)")
ax.set_ylabel("mean sag of the bottom ball after 1 s (m)")
ax.grid(True, which="both", alpha=0.3)
ax.legend(fontsize=7, loc="lower left")
ax.set_title("Pinned paper dumbbell (2,489 particles, 98 pinned), gravity, undamped, fracture off, 60 Hz")
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=110)
print("wrote", sys.argv[2])
