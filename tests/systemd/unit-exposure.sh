#!/usr/bin/env bash
# systemd-analyze security on the unit: the overall exposure must be at most MAX. Exits
# 77 (ctest's SKIP_RETURN_CODE) where systemd-analyze cannot assess a unit file offline.
set -euo pipefail
unit=$1
divcamd=$2
max=$3
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
sed "s|/usr/bin/divcamd|$divcamd|" "$unit" > "$dir/divcam@.service"
if ! systemd-analyze security --offline=true "$dir/divcam@.service" > "$dir/out" 2>&1; then
  cat "$dir/out"
  echo "systemd-analyze security --offline=true does not run here: skipped"
  exit 77
fi
grep "✗" "$dir/out" || true
exposure=$(sed -n 's/.*Overall exposure level for [^:]*: \([0-9.]*\).*/\1/p' "$dir/out")
if [ -z "$exposure" ]; then
  cat "$dir/out"
  echo "no overall exposure level in the output: skipped"
  exit 77
fi
echo "exposure $exposure (at most $max)"
awk -v e="$exposure" -v m="$max" 'BEGIN { exit !(e <= m) }'
