#!/usr/bin/env bash
# koi run FOLDER on Snakemake (docs/pipeline.md, "A folder of videos on Snakemake and SLURM"): the
# batch of two rendered clips and a corrupt file run by koi itself and by `snakemake --cores 2` on
# the Snakefile `koi run FOLDER -o DIR --snakefile` writes must give the same index.csv, byte for
# byte; the failed video is a recorded outcome, not a failed workflow; a second snakemake has
# nothing to do.
# Usage: test_run_folder_snakemake.sh KOI SOURCE_DIR WORK_DIR   (exit 77: skipped)
set -euo pipefail
koi="$1"; src="$2"; dir="$3"
fail() { echo "FAIL (run folder on snakemake): $*" >&2; exit 1; }
if ! command -v snakemake > /dev/null; then
  echo "SKIP: snakemake is not installed (Debian package snakemake; ./run.sh installs it)"
  exit 77
fi
export OMP_WAIT_POLICY=passive
rm -rf "$dir"; mkdir -p "$dir/videos"
for c in ht mt; do
  "$koi" render "$src/data/cases/$c.json" -o "$dir/videos/$c.avi" --speed 0.5 \
    --width 320 --height 160 --pixels-per-metre 2500 --noise 0.01 > /dev/null || fail "koi render $c"
done
head -c 4000 /dev/zero | tr '\0' 'x' > "$dir/videos/broken.mp4"
cat > "$dir/videos/koi.videos.json" <<'JSON'
{"videos": [{"video": "mt.avi", "name": "mt_clip"}]}
JSON
flags=(--fps 100 --pixels-per-metre 2500 --cells-per-length 16)

set +e
"$koi" run "$dir/videos" -o "$dir/local" "${flags[@]}" --jobs 2 > "$dir/local.log" 2>&1; rc=$?
set -e
[ "$rc" -eq 1 ] || { cat "$dir/local.log"; fail "local batch with one corrupt video: exit $rc, expected 1"; }

"$koi" run "$dir/videos" -o "$dir/snake" "${flags[@]}" --jobs 2 --snakefile > "$dir/snakefile.log" 2>&1 \
  || { cat "$dir/snakefile.log"; fail "--snakefile"; }
[ -s "$dir/snake/Snakefile" ] || fail "no Snakefile"
[ ! -e "$dir/snake/index.csv" ] && [ ! -e "$dir/snake/ht" ] || fail "--snakefile ran something"
grep -q '^THREADS = 1 ' "$dir/snake/Snakefile" || fail "THREADS is not cores / --jobs (2 / 2): $(grep THREADS "$dir/snake/Snakefile" | head -1)"
if ! (cd "$dir" && snakemake -s snake/Snakefile --cores 2 > "$dir/snakemake.log" 2>&1); then
  tail -n 40 "$dir/snakemake.log"; fail "snakemake --cores 2"
fi
for r in ht mt_clip broken; do
  [ -s "$dir/snake/$r/batch.status.json" ] || fail "no $r/batch.status.json"
done
grep -q '"status": "failed"' "$dir/snake/broken/batch.status.json" || fail "broken.mp4 is not recorded as failed"
[ -s "$dir/snake/ht/report.html" ] && [ -s "$dir/snake/mt_clip/report.html" ] || fail "a clip has no report"
cmp "$dir/local/index.csv" "$dir/snake/index.csv" \
  || { diff "$dir/local/index.csv" "$dir/snake/index.csv" >&2 || true; fail "index.csv: local and snakemake differ"; }
grep -q 'href="ht/report.html"' "$dir/snake/index.html" || fail "index.html does not link ht/report.html"
(cd "$dir" && snakemake -s snake/Snakefile --cores 2 > "$dir/snakemake2.log" 2>&1) || fail "second snakemake"
grep -q "Nothing to be done" "$dir/snakemake2.log" || { cat "$dir/snakemake2.log"; fail "the second snakemake ran jobs"; }

# The pieces alone: --index rebuilds the same index from the run folders; --only on a video that
# is not in the folder is a one-line error.
rm "$dir/local/index.csv"
"$koi" run "$dir/videos" -o "$dir/local" "${flags[@]}" --index > "$dir/index.log" 2>&1 || { cat "$dir/index.log"; fail "--index"; }
cmp "$dir/local/index.csv" "$dir/snake/index.csv" || fail "--index built another index.csv"
set +e
msg=$("$koi" run "$dir/videos" -o "$dir/local" "${flags[@]}" --only nothere.avi 2>&1); rc=$?
set -e
[ "$rc" -eq 1 ] && [ "$(echo "$msg" | wc -l)" -eq 1 ] && echo "$msg" | grep -q "nothere.avi: no such video" \
  || fail "--only on a missing video: $rc $msg"
echo "run folder on snakemake: index.csv identical to the local batch's ($(($(wc -l < "$dir/local/index.csv") - 1)) rows)"
