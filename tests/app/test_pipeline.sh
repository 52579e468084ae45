#!/usr/bin/env bash
# koi demo end to end at a coarse resolution, then checks of the run folder, the rerun rules and
# bad input. Exits non-zero with a message on the first failed check.
set -euo pipefail
koi="$1"
dir="$2"
rm -rf "$dir"
fail() { echo "FAIL: $*" >&2; exit 1; }

"$koi" demo -o "$dir" --cells-per-length 32 > "$dir.log" 2>&1 || { cat "$dir.log"; fail "koi demo exited non-zero"; }
grep -q "koi demo: report $dir/run/report.html" "$dir.log" || fail "demo did not print the report path"
for f in run/report.html run/run.json run/tracking/midlines.json run/tracking/midlines.csv \
         run/bouts/bout00/fit.json run/bouts/bout00/tracked.csv run/bouts/bout00/sim/timeseries.csv \
         run/bouts/bout00/sim/result.json sample/ht_demo.avi sample/truth.json; do
  [ -s "$dir/$f" ] || fail "missing $f"
done
head -1 "$dir/run/bouts/bout00/tracked.csv" | grep -qx "t_s,x_m,y_m,u_m_s,v_m_s,speed_m_s,heading_deg,turning_deg" || fail "tracked.csv header"
grep -Eq '"mode": *"HT"' "$dir/run/bouts/bout00/fit.json" || fail "the HT sample was not classified HT"
grep -Eq '"demo": *true' "$dir/run/run.json" || fail "run.json does not say demo"
grep -q "<img\|<svg" "$dir/run/report.html" || fail "report has no figures"

# A rerun with unchanged inputs redoes nothing: every stage's output keeps its modification time.
before=$(stat -c %Y "$dir/run/tracking/midlines.json" "$dir/run/bouts/bout00/fit.json" "$dir/run/bouts/bout00/sim/timeseries.csv")
sleep 1
"$koi" demo -o "$dir" --cells-per-length 32 > "$dir.rerun.log" 2>&1 || { cat "$dir.rerun.log"; fail "rerun failed"; }
after=$(stat -c %Y "$dir/run/tracking/midlines.json" "$dir/run/bouts/bout00/fit.json" "$dir/run/bouts/bout00/sim/timeseries.csv")
[ "$before" = "$after" ] || fail "the rerun redid a finished stage"
grep -q "tracking up to date" "$dir.rerun.log" || fail "the rerun did not report the tracking as up to date"

# koi run --verify on the demo's video: each bout's simulation on three grids (32, 24, 18 cells/L)
# with its verification.json, and the report's discretization table; the plain run's report says
# that the numerical error was not estimated.
"$koi" run "$dir/sample/ht_demo.avi" -o "$dir/verified" --fps 100 --pixels-per-metre 4000 --cells-per-length 32 --verify \
  > "$dir.verify.log" 2>&1 || { cat "$dir.verify.log"; fail "koi run --verify exited non-zero"; }
for f in verification.json result.json verify/32/result.json verify/24/result.json verify/18/result.json; do
  [ -s "$dir/verified/bouts/bout00/sim/$f" ] || fail "koi run --verify: missing sim/$f"
done
grep -q '"format": "koi.verification/1"' "$dir/verified/bouts/bout00/sim/verification.json" || fail "verification.json format"
grep -q '<table class="uncertainty">' "$dir/verified/report.html" || fail "the --verify run's report has no uncertainty table"
grep -q 'Numerical error not estimated' "$dir/run/report.html" || fail "the plain run's report does not say the error was not estimated"

# Both at once (issue 17's koi run --verify --ensemble N): the ensemble runs first, then the three
# grids; sim/ keeps ensemble.json and becomes the fine grid's folder with its verification block,
# and the report shows the GCI table next to the fit-propagated intervals.
"$koi" run "$dir/sample/ht_demo.avi" -o "$dir/both" --fps 100 --pixels-per-metre 4000 --cells-per-length 32 --verify \
  --ensemble 3 > "$dir.both.log" 2>&1 || { cat "$dir.both.log"; fail "koi run --verify --ensemble exited non-zero"; }
both="$dir/both/bouts/bout00/sim"
for f in verification.json ensemble.json ensemble/2/result.json verify/18/result.json; do
  [ -s "$both/$f" ] || fail "koi run --verify --ensemble: missing sim/$f"
done
grep -q '"verification"' "$both/result.json" || fail "--verify --ensemble: result.json lost its verification block"
grep -q '<table class="uncertainty">' "$dir/both/report.html" || fail "--verify --ensemble: no uncertainty table"
grep -q "(fit)" "$dir/both/report.html" || fail "--verify --ensemble: no fit-propagated interval"

# Bad input: one line naming the file, exit status 1.
set +e
msg=$("$koi" run "$dir/no-such-video.avi" -o "$dir/bad" 2>&1); rc=$?
set -e
[ "$rc" -eq 1 ] || fail "missing video: exit $rc"
[ "$(echo "$msg" | wc -l)" -eq 1 ] || fail "missing video: not one line: $msg"
echo "$msg" | grep -q "no-such-video.avi" || fail "missing video: message does not name the file: $msg"
echo "pipeline checks passed"

# koi run --ensemble on the same sample video.
bash "$(dirname "$0")/test_run_ensemble.sh" "$koi" "$dir"
