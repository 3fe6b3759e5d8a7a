#!/usr/bin/python3
"""cleave-view under a virtual X server (Debian's xvfb), driven by input scripts.

  shot:    with the bodies framed (key f), a scripted left click shoots a ball from the camera; N frames later the overlay's figures
           (written beside the screenshot) count more than one fragment and some fracture events, and
           the picture differs from frame 0's. The control run, the same frames without the click,
           keeps one fragment and no fracture event: the shot, not the scene, broke the body.
  session: a scripted session (shots, a particle dragged with the right button, settings keys, then w)
           is written as session.json + session.trace; cleave-run --check replays it; the same session
           with its first recorded event altered fails the check (the events are what reproduce it).

usage: check_viewer.py shot    VIEW RUN SCENE OUT FRAMES X Y [KEY ...] [--set K=V ...]
         (the keys are pressed at frame 0 in the click run, e.g. ] for a ball twice as heavy)
       check_viewer.py session VIEW RUN SCENE OUT SCRIPT FRAMES [--set K=V ...]
Run with Debian's /usr/bin/python3 (matplotlib reads the PNGs)."""
import json
import os
import shutil
import subprocess
import sys

import matplotlib.image


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def view(exe, scene, out, name, frames, script_lines, sets, extra=()):
    script = os.path.join(out, name + ".script")
    with open(script, "w") as f:
        f.write("\n".join(script_lines) + "\n")
    shot = os.path.join(out, name + ".png")
    cmd = ["xvfb-run", "-a", "-s", "-screen 0 1024x768x24", exe, scene, "--frames", str(frames), "--screenshot", shot,
           "--script", script, "--width", "640", "--height", "480", *extra]
    for s in sets:
        cmd += ["--set", s]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    print(r.stdout + r.stderr)
    if r.returncode != 0:
        fail(f"{name}: cleave-view exited with {r.returncode}")
    with open(os.path.join(out, name + ".json")) as f:
        figures = json.load(f)
    print(f"{name}: frame {figures['frame']}, fragments {figures['fragments']}, "
          f"fracture events {figures['fracture_events']}, shots {figures['shots']}")
    return figures, matplotlib.image.imread(shot)


def changed_fraction(a, b):
    if a.shape != b.shape:
        fail(f"screenshots differ in size: {a.shape} vs {b.shape}")
    return float((abs(a - b).max(axis=2) > 0.1).mean())


def shot(exe, run, scene, out, frames, x, y, keys, sets):
    # Every run first frames the bodies (f), so the window's centre shows the body whatever the scene's camera.
    start, image0 = view(exe, scene, out, "frame0", 0, ["0 key f"], sets)
    if start["fragments"] != 1 or start["fracture_events"] != 0:
        fail("frame 0 should show the body whole")
    control, _ = view(exe, scene, out, "no_click", frames, ["0 key f"], sets)
    if control["fragments"] != 1 or control["fracture_events"] != 0 or control["shots"] != 0:
        fail("without a click the body should stay whole (the control)")
    hit, image = view(exe, scene, out, "click", frames, ["0 key f", *[f"0 key {k}" for k in keys], f"5 click {x} {y}"],
                     sets)
    if hit["shots"] != 1:
        fail("the click should have shot one ball")
    if hit["fragments"] < 2 or hit["fracture_events"] < 1:
        fail("the shot ball should have broken the body")
    changed = changed_fraction(image0, image)
    print(f"pixels changed from frame 0: {100 * changed:.1f}%")
    if changed < 0.02:
        fail("the picture after the shot should differ from frame 0's in over 2% of its pixels")


def tamper(event):
    """The same event with its effect changed: a lighter, slower ball; a slower pin; a weaker setting."""
    if "rigidBody" in event:
        event["rigidBody"]["velocity"] = [0.5 * v for v in event["rigidBody"]["velocity"]]
    elif "pin" in event:
        event["pin"]["velocity"] = [0.5 * v + 0.1 for v in event["pin"]["velocity"]]
    elif "settings" in event:
        s = event["settings"]
        if "iterations" in s:
            s["iterations"] = max(1, s["iterations"] // 2)
        if "toughness" in s:
            s["toughness"] *= 0.5
        if "stiffness" in s:
            s["stiffness"] *= 0.5
    else:
        fail("the first recorded event is an unpin: nothing to alter")


def session(exe, run, scene, out, script_path, frames, sets):
    folder = os.path.join(out, "session")
    shutil.rmtree(folder, ignore_errors=True)
    with open(script_path) as f:
        lines = f.read().splitlines()
    view(exe, scene, out, "session", frames, lines, sets, ["--session", folder])
    replay = os.path.join(folder, "session.json")
    trace = os.path.join(folder, "session.trace")
    for path in (replay, trace, os.path.join(folder, "body0.snapshot")):
        if not os.path.isfile(path) or os.path.getsize(path) == 0:
            fail(f"{path} was not written")
    with open(replay) as f:
        doc = json.load(f)
    events = doc.get("events", [])
    kinds = sorted({k for e in events for k in e if k != "step"})
    print(f"recorded {len(events)} events: {', '.join(kinds)}")
    if not events:
        fail("the session recorded no events")
    r = subprocess.run([run, replay, "--check", trace, "--no-outputs", "--quiet"], capture_output=True, text=True,
                       timeout=300)
    print(r.stdout + r.stderr)
    if r.returncode != 0 or "check passed" not in r.stdout:
        fail("cleave-run --check should replay the session")
    tamper(events[0])
    altered = os.path.join(folder, "altered.json")
    with open(altered, "w") as f:
        json.dump(doc, f)
    r = subprocess.run([run, altered, "--check", trace, "--no-outputs", "--quiet"], capture_output=True, text=True,
                       timeout=300)
    print(r.stdout + r.stderr)
    if r.returncode != 1 or "check failed" not in r.stderr:
        fail("the session with its first event altered should fail the check")


def main():
    args = sys.argv[1:]
    sets = []
    while "--set" in args:
        i = args.index("--set")
        sets.append(args[i + 1])
        del args[i:i + 2]
    mode, exe, run, scene, out = args[:5]
    os.makedirs(out, exist_ok=True)
    if mode == "shot":
        shot(exe, run, scene, out, int(args[5]), args[6], args[7], args[8:], sets)
    elif mode == "session":
        session(exe, run, scene, out, args[5], int(args[6]), sets)
    else:
        fail(f"unknown mode {mode}")
    print("ok")


if __name__ == "__main__":
    main()
