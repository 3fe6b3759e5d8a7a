#!/usr/bin/python3
"""Prints the README's benchmark tables (targets T1-T9 and presets) from a results folder, so the README
section can be refreshed after a rerun. usage: markdown_tables.py bench/results/<machine>"""
import csv
import glob
import json
import os
import sys

folder = sys.argv[1]


def read(name):
    with open(f"{folder}/{name}") as f:
        return [r for r in csv.DictReader(line for line in f if not line.startswith("#"))]


print("| id | measure | measured | target | met |")
print("|---|---|---|---|---|")
for r in read("targets.csv"):
    print(f"| {r['id']} | {r['measure']} | {r['value']} | {r['target']} | {r['met']} |")

# Which shipped scene uses each preset (the "preset" key of a body in demos/scenes/*.json).
scenes = {}
for path in sorted(glob.glob(os.path.join(os.path.dirname(__file__), "..", "demos", "scenes", "*.json"))):
    with open(path) as f:
        for body in json.load(f).get("bodies", []):
            if "preset" in body:
                scenes.setdefault(body["preset"], []).append(os.path.basename(path))
print()
print("| preset | passes × substeps | rings | dt | rotation | cost (ms per 60 Hz frame, dumbbell pull) | tip-sag error / length "
      "| drop RMS error (m) | time to fracture (s) | crack roughness / bar radius | on this run's front | used by |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
for r in read("presets.csv"):
    if r["source"] != "shipped":
        continue
    dt = f"1/{round(1 / float(r['dt']))}"
    used = ", ".join(f"`{s}`" for s in sorted(set(scenes.get(r["preset"], [])))) or "none"
    print(f"| {r['preset']} | {r['iterations']} × {r.get('substeps', '1')} | {r['rings']} | {dt} | {r['rotation']} | {float(r['frame_ms']):.2f} "
          f"| {float(r['sag_error']):.3g} | {float(r['trajectory_rms_m']):.3g} | {r['fracture_time_s']} "
          f"| {float(r['roughness']):.3g} | {r['on_front']} | {used} |")
picks = [r for r in read("presets.csv") if r["source"] == "front"]
if picks:
    print()
    print("Picked by the Pareto rule from this run: " + "; ".join(
        f"{r['preset']} {r['iterations']} it {r['rings']}-ring {r['rotation']} dt 1/{round(1 / float(r['dt']))}"
        for r in picks) + ".")
