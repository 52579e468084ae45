#!/usr/bin/env bash
# koi run FOLDER -o DIR (docs/pipeline.md, "A folder of videos"): two rendered clips (HT and MT on
# a straight path at a known speed) and one corrupt file, per-video scales from the folder's
# koi.videos.json, 16 cells/L. Two run folders and one failure with its reason, all three in the
# index; a rerun redoes nothing; an image folder is still one recording.
# Usage: test_run_folder.sh KOI SOURCE_DIR WORK_DIR. Exits non-zero with a message on the first failed check.
set -euo pipefail
koi="$1"; src="$2"; dir="$3"
fail() { echo "FAIL (run folder): $*" >&2; exit 1; }
rm -rf "$dir"; mkdir -p "$dir/videos"
speed=0.5   # L/s, the rendered straight path
for c in ht mt; do
  "$koi" render "$src/data/cases/$c.json" -o "$dir/videos/$c.avi" --truth "$dir/$c.truth.json" --speed $speed \
    --width 320 --height 160 --pixels-per-metre 2500 --noise 0.01 > /dev/null || fail "koi render $c"
done
head -c 4000 /dev/zero | tr '\0' 'x' > "$dir/videos/broken.mp4"   # a "video" that is text
# The command line's wrong scale is replaced by each manifest entry's; mt.avi runs into mt_clip/.
cat > "$dir/videos/koi.videos.json" <<'EOF'
{"videos": [{"video": "ht.avi", "pixels_per_metre": 2500},
            {"video": "mt.avi", "pixels_per_metre": 2500, "name": "mt_clip"}]}
EOF
out="$dir/out"
run() { "$koi" run "$dir/videos" -o "$out" --fps 100 --pixels-per-metre 1000 --cells-per-length 16 --jobs 2; }
set +e
run > "$dir/run1.log" 2>&1; rc=$?
set -e
[ "$rc" -eq 1 ] || { cat "$dir/run1.log"; fail "one failed video: exit $rc, expected 1"; }
grep -q "3 videos: 2 done (0 already), 1 failed, 0 not run" "$dir/run1.log" || { cat "$dir/run1.log"; fail "summary line"; }
for r in ht mt_clip; do
  [ -s "$out/$r/report.html" ] || fail "no $r/report.html"
  [ -s "$out/$r/bouts/bout00/sim/result.json" ] || fail "$r was not simulated"
  grep -Eq '"pixels_per_metre": *2500' "$out/$r/tracking/midlines.json" || fail "$r: the manifest's scale did not replace --pixels-per-metre"
  grep -Eq '"resolution_cells_per_length": *16' "$out/$r/run.json" || fail "$r: --cells-per-length was not passed on"
done
[ ! -e "$out/broken/report.html" ] || fail "the corrupt file has a report"
grep -q "broken.mp4: cannot open as a video" "$out/broken/failed.txt" || fail "failed.txt: $(cat "$out/broken/failed.txt")"

csv="$out/index.csv"
head -1 "$csv" | grep -qx "video,status,frames,frames_tracked,bout,fit_status,mode,T_s,U_a_tracked_L_per_T,U_a_predicted_L_per_T,U_a_error_pct,turning_tracked_deg,turning_predicted_deg,run_folder,reason" \
  || fail "index.csv header: $(head -1 "$csv")"
[ "$(tail -n +2 "$csv" | cut -d, -f1 | sort -u | tr '\n' ' ')" = "broken.mp4 ht.avi mt.avi " ] || fail "index.csv does not list the three videos"
grep -q '^broken.mp4,failed,.*cannot open as a video' "$csv" || fail "index.csv: the failure and its reason"
# Against the rendering, not against koi's own numbers: every frame tracked, T of the case (HT
# 0.32 s, MT 0.16 s) and the tracked mean speed of the straight path, speed · T in L/T, within 2 %.
frames_rendered=$(grep -o '"frame":' "$dir/ht.truth.json" | wc -l)
awk -F, -v n="$frames_rendered" -v s=$speed '
  $1 == "ht.avi" || $1 == "mt.avi" {
    T = $1 == "ht.avi" ? 0.32 : 0.16
    if ($2 != "done" || $6 != "ok") { print "status " $2 " / fit " $6 " for " $1; bad = 1 }
    if ($3 != n || $4 != n) { print $1 ": frames " $3 ", tracked " $4 ", rendered " n; bad = 1 }
    if (($8 - T) / T > 0.02 || (T - $8) / T > 0.02) { print $1 ": T " $8 " s, case " T; bad = 1 }
    if (($9 - s * T) / (s * T) > 0.02 || (s * T - $9) / (s * T) > 0.02) { print $1 ": U_a tracked " $9 " L/T, rendered " s * T; bad = 1 }
    if ($10 == "") { print $1 ": no predicted U_a"; bad = 1 }
    rows++
  }
  END { exit bad || rows != 2 }' "$csv" || fail "index.csv values (above)"
html="$out/index.html"
grep -q 'href="ht/report.html"' "$html" || fail "index.html does not link ht/report.html"
grep -q 'href="mt_clip/report.html"' "$html" || fail "index.html does not link mt_clip/report.html"
grep -q 'href="broken/koi.log"' "$html" || fail "index.html does not link the failed video's log"
grep -q 'cannot open as a video' "$html" || fail "index.html does not give the failure's reason"
if grep -Eq '<(script|img|link)[^>]*(src|href)="https?:' "$html"; then fail "index.html loads something from the network"; fi

# A rerun redoes nothing: no file of a finished run folder is rewritten, and the index is the same.
cp "$csv" "$dir/index1.csv"
touch "$dir/marker"; sleep 1
set +e
run > "$dir/run2.log" 2>&1; rc=$?
set -e
[ "$rc" -eq 1 ] || fail "rerun: exit $rc"
grep -q "3 videos: 2 done (2 already), 1 failed" "$dir/run2.log" || { cat "$dir/run2.log"; fail "rerun summary"; }
newer=$(find "$out/ht" "$out/mt_clip" -newer "$dir/marker" | head -3)
[ -z "$newer" ] || fail "the rerun rewrote $newer"
cmp -s "$csv" "$dir/index1.csv" || fail "the rerun changed index.csv"

# Killed (SIGKILL) while a simulation runs and run again: its running koi run children die with
# it, and the rerun finishes to the same index as the uninterrupted run (the killed stage redone,
# the simulation resumed from its checkpoint).
killed="$dir/killed"
"$koi" run "$dir/videos" -o "$killed" --fps 100 --pixels-per-metre 1000 --cells-per-length 16 --jobs 2 > "$dir/kill.log" 2>&1 &
pid=$!
for _ in $(seq 600); do
  compgen -G "$killed/*/bouts/bout00/sim.started.json" > /dev/null && break
  sleep 0.1
done
kill -9 "$pid" 2> /dev/null || true
wait "$pid" 2> /dev/null || true
sleep 0.5
if pgrep -f -- "-o $killed/" > /dev/null; then fail "a koi run child outlived the killed batch"; fi
[ ! -e "$killed/ht/report.html" ] || [ ! -e "$killed/mt_clip/report.html" ] || fail "the kill came after both runs had finished"
set +e
"$koi" run "$dir/videos" -o "$killed" --fps 100 --pixels-per-metre 1000 --cells-per-length 16 --jobs 2 > "$dir/kill2.log" 2>&1
set -e
cmp -s "$killed/index.csv" "$csv" || { diff "$killed/index.csv" "$csv" >&2 || true; fail "killed and rerun: index.csv differs from the uninterrupted run's"; }

# Not a folder of videos: an image folder is tracked as one recording, as before.
"$koi" render "$src/data/cases/ht.json" -o "$dir/frames" --speed $speed --width 320 --height 160 \
  --pixels-per-metre 2500 --noise 0.01 > /dev/null || fail "koi render to PNG frames"
"$koi" run "$dir/frames" -o "$dir/seq" --fps 100 --pixels-per-metre 2500 --cells-per-length 16 > "$dir/seq.log" 2>&1 \
  || { cat "$dir/seq.log"; fail "koi run on an image folder"; }
[ -s "$dir/seq/run.json" ] && [ ! -e "$dir/seq/index.html" ] || fail "the image folder was not run as one recording"

# One-line errors: a folder with images and videos, --jobs on one video.
cp "$dir/videos/ht.avi" "$dir/frames/"
set +e
msg=$("$koi" run "$dir/frames" -o "$dir/mixed" 2>&1); rc=$?
set -e
[ "$rc" -eq 1 ] && [ "$(echo "$msg" | wc -l)" -eq 1 ] && echo "$msg" | grep -q "both videos and images" || fail "mixed folder: $rc $msg"
set +e
msg=$("$koi" run "$dir/videos/ht.avi" -o "$dir/one" --jobs 2 2>&1); rc=$?
set -e
[ "$rc" -eq 1 ] && echo "$msg" | grep -q "for a folder of videos" || fail "--jobs on one video: $rc $msg"
echo "run folder checks passed"
