#!/usr/bin/env bash
# Fails when a README example and the compiled test's copy of it differ.
# Usage: check_readme_example.sh [README heading] [test file, relative to the repository root]
# (defaults: the core example). The README side is the first ```cpp block after the heading, the test
# side the lines between "--- README begin ---" and "--- README end ---"; both are compared line by line
# without leading spaces and blank lines. The block's #include lines must appear in the test file.
set -euo pipefail
root="$(dirname "$0")/.."
heading="${1:-## Using the core}"
testfile="${2:-tests/core/body/test_readme_example.cpp}"
block=$(awk -v h="$heading" '$0 == h {found = 1; next} found && !inside && $0 == "```cpp" {inside = 1; next}
  inside && $0 == "```" {exit} inside {print}' "$root/README.md")
if [ -z "$block" ]; then echo "README.md: no \`\`\`cpp block after \"$heading\""; exit 1; fi
readme=$(echo "$block" | grep -v '^#include' | sed 's/^ *//' | grep -v '^$' || true)
test=$(sed -n '/--- README begin ---/,/--- README end ---/p' "$root/$testfile" | grep -v -- '--- README' | sed 's/^ *//' | grep -v '^$' || true)
status=0
while IFS= read -r inc; do
  grep -Fxq "$inc" "$root/$testfile" || { echo "$testfile lacks the README's '$inc'"; status=1; }
done < <(echo "$block" | grep '^#include' || true)
if [ "$readme" != "$test" ]; then
  echo "README example under \"$heading\" and $testfile differ:"; diff <(echo "$readme") <(echo "$test") || true; status=1
fi
[ $status = 0 ] && echo "README example under \"$heading\" matches $testfile"
exit $status
