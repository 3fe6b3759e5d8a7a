#!/usr/bin/env bash
# Extensions in any case: a scene whose meshes are TET.OBJ (meshed) and INV.NODE (TetGen, with INV.ELE)
# runs like one with lower-case names.   usage: check_upper_case.sh CLEAVE_RUN SOURCE_DIR WORK_DIR
set -eu
exe=$1 src=$2 work=$3
rm -rf "$work"
mkdir -p "$work"
cp "$src/tests/scenes_bad/tet.obj" "$work/TET.OBJ"
cp "$src/tests/data/meshes/inverted.node" "$work/INV.NODE"
cp "$src/tests/data/meshes/inverted.ele" "$work/INV.ELE"
cat > "$work/scene.json" <<'JSON'
{"bodies": [{"mesh": {"file": "TET.OBJ", "targetVertices": 200}},
            {"mesh": {"file": "INV.NODE"}, "position": [3, 0, 0]}]}
JSON
"$exe" "$work/scene.json" --frames 2 --no-outputs
