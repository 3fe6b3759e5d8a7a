#!/usr/bin/env python3
"""A stopped run leaves whole outputs: SIGTERM or SIGINT sent to a running cleave-run must end it after a
whole frame with exit 128 + signal, stats.csv holding only whole rows (one per step run, steps 1..n in
order), a shorter trace that `--check` replays, and a message saying what was written.

usage: check_stop.py CLEAVE_RUN SCENE WORK_DIR TERM|INT [cleave-run args...]
"""
import os
import signal
import subprocess
import sys
import time

exe, scene, work, which = sys.argv[1:5]
extra = sys.argv[5:]
sig = {"TERM": signal.SIGTERM, "INT": signal.SIGINT}[which]
os.makedirs(work, exist_ok=True)
out, trace = os.path.join(work, "out"), os.path.join(work, "stopped.trace")
for f in (trace, os.path.join(out, "stats.csv")):
    if os.path.exists(f):
        os.remove(f)

def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)

# Long enough that it is still running when the signal comes; stats.csv on, pictures off.
cmd = [exe, scene, "--out", out, "--record", trace, "--frames", "20000", "--set", 'outputs={"stats": true}'] + extra
run = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
stats = os.path.join(out, "stats.csv")
deadline = time.time() + 120
while time.time() < deadline and run.poll() is None:
    if os.path.exists(stats) and os.path.getsize(stats) > 4000:  # some tens of steps run
        break
    time.sleep(0.05)
if run.poll() is not None:
    fail("cleave-run ended before the signal: " + run.stdout.read())
run.send_signal(sig)
log, _ = run.communicate(timeout=120)
print(log)
if run.returncode != 128 + sig:
    fail(f"exit code {run.returncode}, expected {128 + sig}")

rows = open(stats).read().split("\n")
if rows[-1] != "":
    fail("stats.csv does not end with a newline: its last row is cut")
header, rows = rows[0].split(","), rows[1:-1]
for k, row in enumerate(rows):
    fields = row.split(",")
    if len(fields) != len(header) or fields[0] != str(k + 1):
        fail(f"stats.csv row {k + 2} is not whole step {k + 1}: {row!r}")
steps = len(rows)
if f"stopped by SIG{which} after frame" not in log or f"{steps} rows in" not in log:
    fail(f"the message does not say what was written ({steps} rows)")
if not f"trace {trace} of " in log:
    fail("the message does not name the trace")

check = subprocess.run([exe, scene, "--check", trace, "--no-outputs", "--quiet"] + extra, capture_output=True, text=True)
print(check.stdout + check.stderr)
if check.returncode != 0 or f"check passed: {steps} steps" not in check.stdout:
    fail(f"--check of the shorter trace: exit {check.returncode}, expected it to pass over {steps} steps")
print(f"ok: stopped by SIG{which} with exit {run.returncode}, {steps} whole rows, the shorter trace replays")
