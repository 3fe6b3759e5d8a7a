#!/usr/bin/env bash
# A scene that runs but must warn: cleave-run exits 0, says TEXT, and the stats.csv column COLUMN is 1 in
# every row (the state the warning names, marked per step).
#   usage: check_warns.sh CLEAVE_RUN SCENE OUT_DIR "TEXT" COLUMN
set -u
exe=$1 scene=$2 out=$3 text=$4 column=$5
rm -rf "$out"
msg=$("$exe" "$scene" --out "$out" 2>&1)
rc=$?
echo "$msg"
if [ "$rc" -ne 0 ]; then echo "FAIL: exit code $rc, expected 0"; exit 1; fi
if ! grep -qF -- "$text" <<<"$msg"; then echo "FAIL: no warning: $text"; exit 1; fi
bad=$(awk -F, -v c="$column" 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == c) k = i; if (!k) { print "no column"; exit } }
                               NR > 1 && $k != 1 { n++ } END { if (n) print n " rows" }' "$out/stats.csv")
if [ -n "$bad" ]; then echo "FAIL: stats.csv $column is not 1 in every row ($bad)"; exit 1; fi
echo "ok: warned, and stats.csv marks $column in every row"
