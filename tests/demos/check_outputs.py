#!/usr/bin/python3
"""Reads back what cleave-run wrote into an output folder with an independent reader (Debian's
python3-meshio): every OBJ, PLY and VTU must load with points and triangles; OBJ files must put
fracture faces in their own group/material; the .pvd must list the .vtu files that exist; stats.csv
must have a row per step (steps 1..N in order, each frame the same number of substeps, ending at
frame F when --frames F is given).

usage: /usr/bin/python3 check_outputs.py OUTPUT_DIR [--expect-fracture] [--frames F]
Run with Debian's /usr/bin/python3 (meshio is a Debian package, not a pip one)."""
import glob
import os
import sys
import xml.etree.ElementTree as ET

import meshio


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def check_mesh(path, fmt):
    m = meshio.read(path, file_format=fmt)
    if len(m.points) == 0:
        fail(f"{path}: no points")
    tris = sum(len(b.data) for b in m.cells if b.type == "triangle")
    if tris == 0:
        fail(f"{path}: no triangles")
    for b in m.cells:
        if b.data.max() >= len(m.points) or b.data.min() < 0:
            fail(f"{path}: index out of range")
    return m, tris


def main():
    if len(sys.argv) < 2:
        fail("usage: check_outputs.py OUTPUT_DIR [--expect-fracture]")
    d = sys.argv[1]
    expect_fracture = "--expect-fracture" in sys.argv
    frames_run = None  # --frames F: the run's frame count, so stats.csv must end at frame F
    if "--frames" in sys.argv:
        frames_run = int(sys.argv[sys.argv.index("--frames") + 1])
    objs = sorted(glob.glob(os.path.join(d, "surface_*.obj")))
    vtus = sorted(glob.glob(os.path.join(d, "surface_*.vtu")))
    plys = sorted(glob.glob(os.path.join(d, "surface_*.ply")))
    if not objs and not vtus and not plys:
        fail(f"{d}: no OBJ, VTU or PLY output")
    fracture_seen = False
    for p in objs:
        _, tris = check_mesh(p, "obj")
        text = open(p).read()
        if "mtllib surface.mtl" not in text:
            fail(f"{p}: no mtllib line")
        if "usemtl fracture" in text:
            if "g fracture" not in text:
                fail(f"{p}: fracture material without its group")
            fracture_seen = True
    if objs and not os.path.exists(os.path.join(d, "surface.mtl")):
        fail(f"{d}: surface.mtl missing")
    for p in plys:
        m, _ = check_mesh(p, "ply")
        if "fracture" not in m.cell_data:
            fail(f"{p}: no per-face fracture flag ({list(m.cell_data)})")
    for p in vtus:
        m, tris = check_mesh(p, "vtu")
        for name in ("fracture", "fragment", "body"):
            if name not in m.cell_data:
                fail(f"{p}: cell data {name} missing")
        if "normal" not in m.point_data:
            fail(f"{p}: point data normal missing")
        if m.cell_data["fracture"][0].max() > 0:
            fracture_seen = True
    if vtus:
        pvd = os.path.join(d, "surface.pvd")
        files = [e.get("file") for e in ET.parse(pvd).getroot().iter("DataSet")]
        if sorted(os.path.join(d, f) for f in files) != vtus:
            fail(f"{pvd}: lists {files}, folder has {vtus}")
    stats = os.path.join(d, "stats.csv")
    if os.path.exists(stats):
        rows = open(stats).read().strip().split("\n")
        if len(rows) < 2 or not rows[0].startswith("step,frame,time_s,step_ms"):
            fail(f"{stats}: no header or no rows")
        # A row per step: steps 1..N in order, frames 1..F each with the same number of substeps
        # (N = F x substeps), time increasing.
        table = [r.split(",") for r in rows[1:]]
        try:
            steps = [int(r[0]) for r in table]
            frames = [int(r[1]) for r in table]
            times = [float(r[2]) for r in table]
        except (ValueError, IndexError):
            fail(f"{stats}: a row without step, frame and time")
        if steps != list(range(1, len(steps) + 1)):
            fail(f"{stats}: steps are not 1..{len(steps)} in order (a row per step)")
        last_frame = frames[-1]
        if len(steps) % last_frame != 0:
            fail(f"{stats}: {len(steps)} rows for {last_frame} frames")
        if frames_run is not None and last_frame != frames_run:
            fail(f"{stats}: rows end at frame {last_frame}, the run had {frames_run} frames")
        substeps = len(steps) // last_frame
        if frames != [(k - 1) // substeps + 1 for k in steps]:
            fail(f"{stats}: frames do not have {substeps} steps each")
        if any(b <= a for a, b in zip(times, times[1:])):
            fail(f"{stats}: time does not increase from row to row")
    if expect_fracture and not fracture_seen:
        fail(f"{d}: no fracture faces in any output")
    print(f"ok: {len(objs)} OBJ, {len(plys)} PLY, {len(vtus)} VTU read by meshio {meshio.__version__}"
          + (", fracture faces present" if fracture_seen else ""))


main()
