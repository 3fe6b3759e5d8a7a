#!/usr/bin/env bash
# A run refused before it starts writes nothing: exit 2, output matching TEXT, and PATH does not exist.
#   usage: check_refused_before_writing.sh PATH "TEXT" command args...
set -u
path=$1 text=$2
shift 2
rm -rf "$path"
"$(dirname "$0")/check_fails.sh" 2 "$text" "$@" || exit 1
if [ -e "$path" ]; then echo "FAIL: $path was written"; exit 1; fi
echo "ok: nothing written at $path"
