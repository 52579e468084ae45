#!/usr/bin/env bash
# Issue 17's acceptance run: koi run --verify --ensemble N on koi demo's video, then its report
# opened in headless Chromium (tests/report/check_uncertainty_report.sh): every predicted number
# with its error bars, the across-bouts plots' predicted bars, the agreement table's verdicts.
# Usage: test_demo_uncertainty.sh KOI CHECK_SCRIPT WORK_DIR MEMBERS [CELLS_PER_LENGTH]
# Without CELLS_PER_LENGTH koi run uses the simulator's default grid (the heavy CTest). WORK_DIR is
# kept between runs on purpose: koi demo and koi run skip finished stages and resume a killed
# simulation from its checkpoint, so a killed test loses at most the stage it was in. Delete
# WORK_DIR to start from nothing. Wall times and the load are appended to WORK_DIR/timing.txt.
set -euo pipefail
koi=$1 check=$2 work=$3 members=$4 cells=${5:-}
fail() { echo "FAIL: $*" >&2; exit 1; }
mkdir -p "$work"
cell_args=()
[ -z "$cells" ] || cell_args=(--cells-per-length "$cells")

# The demo video: koi demo's defaults (the HT case at its demo resolution, filmed).
"$koi" demo -o "$work/demo" > "$work/demo.log" 2>&1 || { cat "$work/demo.log"; fail "koi demo exited non-zero"; }
video="$work/demo/sample/ht_demo.avi"
[ -s "$video" ] || fail "koi demo wrote no $video"

t0=$(date +%s)
echo "start $(date -u +%FT%TZ) load $(cut -d' ' -f1-3 /proc/loadavg) cores $(nproc) OMP_NUM_THREADS=${OMP_NUM_THREADS:-unset}" >> "$work/timing.txt"
"$koi" run "$video" -o "$work/run" --fps 100 --pixels-per-metre 4000 --verify --ensemble "$members" "${cell_args[@]}" \
  >> "$work/run.log" 2>&1 || { tail -20 "$work/run.log"; fail "koi run --verify --ensemble $members exited non-zero"; }
echo "end   $(date -u +%FT%TZ) load $(cut -d' ' -f1-3 /proc/loadavg) wall $(( $(date +%s) - t0 )) s" >> "$work/timing.txt"

sim="$work/run/bouts/bout00/sim"
for f in verification.json ensemble.json result.json; do [ -s "$sim/$f" ] || fail "missing bout00/sim/$f"; done
grep -Eq "\"members_ok\": *$members" "$sim/ensemble.json" || fail "not $members members finished ($sim/ensemble.json)"
bash "$check" "$work/run" "$work/chromium" "$members"
