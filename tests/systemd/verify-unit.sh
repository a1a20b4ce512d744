#!/usr/bin/env bash
# systemd-analyze verify on the unit, with ExecStart pointed at the divcamd just built
# (verify checks that the executable exists).
set -euo pipefail
unit=$1
divcamd=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
sed "s|/usr/bin/divcamd|$divcamd|" "$unit" > "$dir/divcam@.service"
# verify exits non-zero on errors in the unit; print what it says either way.
systemd-analyze verify "$dir/divcam@.service" 2>&1 | tee "$dir/out"
if grep -E "Unknown|Invalid|Failed|not executable|bad-setting" "$dir/out" | grep -v "man "; then
  echo "systemd-analyze verify reported problems" >&2
  exit 1
fi
echo "unit verified"
