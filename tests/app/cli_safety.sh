#!/usr/bin/env bash
# Issue 18's hostile-user probes of every command (docs/pipeline.md, "Errors and safety"): an
# output that is an input, names from inputs that leave the output folder, NaN/Inf and absurd
# values, --check as strict as the run, up-front estimates, exceptions and Ctrl-C. Each bad
# call must exit non-zero with one line that names the file, and leave its inputs untouched.
# Usage: cli_safety.sh KOI SOURCE_DIR WORK_DIR
set -u
koi=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
status=0
fail() { echo "FAIL: $*"; status=1; }

# expect RC TEXT -- COMMAND...: the exit status, one line on stderr+stdout, and TEXT in it.
expect() {
  local want_rc=$1 text=$2 out rc
  shift 3
  out=$("$@" 2>&1)
  rc=$?
  echo "$* -> rc $rc: $out"
  [ "$rc" -eq "$want_rc" ] || fail "exit status $rc, expected $want_rc"
  [ "$(printf '%s\n' "$out" | wc -l)" -eq 1 ] || fail "more than one line"
  case "$out" in *"$text"*) ;; *) fail "message lacks \"$text\"" ;; esac
  case "$out" in *"terminate called"*|*"json.exception"*|*"std::bad_alloc"*) fail "raw library message" ;; esac
}
untouched() {  # FILE SHA: the input still has its content
  [ "$(sha256sum < "$1")" = "$2" ] || fail "$1 was changed"
}

case=$src/data/cases/ht.json
cp "$case" case.json
"$koi" render case.json -o v.avi --frames 24 --width 200 --height 120 --pixels-per-metre 1500 > /dev/null 2>&1 ||
  { echo "FAIL: koi render of the probe video"; exit 1; }
"$koi" track v.avi -o m.json --csv m.csv --pixels-per-metre 1500 > /dev/null 2>&1 || fail "koi track of the probe video"
v_sha=$(sha256sum < v.avi) case_sha=$(sha256sum < case.json) m_sha=$(sha256sum < m.csv)
mkdir -p pristine && cp v.avi case.json m.csv pristine/

# 1. Outputs never overwrite inputs (or each other), however the path is spelled.
mkdir -p sub && ln -sf v.avi link.avi
expect 1 "v.avi: -o would overwrite the video" -- "$koi" track v.avi -o v.avi --pixels-per-metre 1500
expect 1 "--overlay would overwrite the video" -- "$koi" track v.avi -o x.json --overlay v.avi --pixels-per-metre 1500
expect 1 "-o would overwrite the video" -- "$koi" track v.avi -o sub/../v.avi --pixels-per-metre 1500
expect 1 "-o would overwrite the video" -- "$koi" track v.avi -o link.avi --pixels-per-metre 1500
expect 1 "--csv and -o name the same file" -- "$koi" track v.avi -o y.json --csv y.json --pixels-per-metre 1500
expect 1 "--truth would overwrite the case" -- "$koi" render case.json -o r.avi --truth case.json
cp case.json x_truth.json  # x.avi's default truth file
expect 1 "the default --truth would overwrite the case" -- "$koi" render x_truth.json -o x.avi
expect 1 "-o would overwrite the midlines" -- "$koi" fit m.csv -o m.csv
expect 1 "-o would overwrite the case" -- "$koi" simulate case.json -o case.json
expect 1 "-o would overwrite the video" -- "$koi" run v.avi -o v.avi
expect 1 "-o would overwrite --case" -- "$koi" demo --case case.json -o case.json
mkdir -p run && echo '{}' > run/run.json
expect 1 "-o is a file of the run folder" -- "$koi" report run -o run/run.json
mkdir -p batch && cp m.csv batch/summary.csv && printf '["summary.csv"]' > batch/bouts.json
expect 1 "-o would overwrite the midlines of bout summary" -- "$koi" fit --manifest batch/bouts.json -o batch
untouched v.avi "$v_sha"
untouched case.json "$case_sha"
untouched m.csv "$m_sha"
untouched batch/summary.csv "$m_sha"
grep -q '^{}$' run/run.json || fail "run/run.json was changed"
cp pristine/* .  # the probes below stand on their own even when one above destroyed an input

# 3. Names from inputs stay inside the output folder.
mkdir -p names && cp m.csv names/a.csv
printf '[{"bout": "../../escaped", "input": "a.csv"}]' > names/up.json
expect 1 'bout name "../../escaped" cannot be used in a file name' -- "$koi" fit --manifest names/up.json -o names/out
printf '[{"bout": "/tmp/abs", "input": "a.csv"}]' > names/abs.json
expect 1 "holds a path separator" -- "$koi" fit --manifest names/abs.json -o names/out
printf '[{"bout": "a/b", "input": "a.csv"}]' > names/slash.json
expect 1 "holds a path separator" -- "$koi" fit --manifest names/slash.json -o names/out
printf '[{"bout": "..", "input": "a.csv"}]' > names/dots.json
expect 1 "it names a folder" -- "$koi" fit --manifest names/dots.json -o names/out
[ ! -e escaped.fit.json ] && [ ! -e ../escaped.fit.json ] && [ ! -e /tmp/abs.fit.json ] || fail "a bout was written outside its folder"
sed 's/"name": "ht"/"name": "..\/..\/evil"/' case.json > evil_name.json
expect 1 'name "../../evil" cannot be used in a file name' -- "$koi" demo --case evil_name.json -o demo_evil

# 4. Exceptions: one line naming the file, never "terminate called" or a raw library message.
printf '[{"bout": 3, "input": "a.csv"}]' > names/type.json
expect 1 "names/type.json: unexpected JSON content" -- "$koi" fit --manifest names/type.json -o names/out
# /proc/self exists as a folder but takes no files: every worker's write fails.
printf '[{"bout": "ok", "input": "a.csv"}]' > names/ok.json
expect 1 "/proc/self/ok" -- "$koi" fit --manifest names/ok.json -o /proc/self

# Out of memory (an address-space limit; skipped where the sanitizers' shadow memory cannot start).
for probe in "simulate case.json -o oom_sim --cells-per-length 1024 --threads 1" \
             "render case.json -o oom.avi --width 16384 --height 16384 --frames 1"; do
  # shellcheck disable=SC2086
  out=$( (ulimit -v 700000; "$koi" $probe) 2>&1); rc=$?
  case "$out" in *AddressSanitizer*|*Sanitizer*) echo "skipped under a sanitizer: koi $probe"; continue ;; esac
  echo "koi $probe (ulimit -v 700000) -> rc $rc: $out"
  [ "$rc" -eq 1 ] || fail "out of memory: exit status $rc"
  [ "$(printf '%s\n' "$out" | wc -l)" -eq 1 ] || fail "out of memory: more than one line"
  case "$out" in *"error: case.json: "*) ;; *) fail "out of memory: the message does not name case.json" ;; esac
  case "$out" in *"std::bad_alloc"*|*"alloc.cpp"*) fail "out of memory: raw library message" ;; esac
done

# 6. NaN and Inf are refused where the flags are parsed and where the case is read.
expect 105 "--fps: must be a finite number (got nan)" -- "$koi" track v.avi -o n.json --fps nan
expect 105 "--pixels-per-metre: must be a finite number (got nan)" -- "$koi" track v.avi -o n.json --pixels-per-metre nan
expect 105 "--reynolds: must be a finite number (got nan)" -- "$koi" simulate case.json -o s --reynolds nan --check
expect 105 "--initial-heading-deg: must be a finite number (got inf)" -- "$koi" simulate case.json -o s --initial-heading-deg inf --check
sed 's/"phi0_rad": 4.533323/"phi0_rad": 1e999/' case.json > inf.json
expect 1 "inf.json: malformed JSON: a number is out of the range of a double" -- "$koi" simulate inf.json -o s --check
sed 's/"cells_per_length": 0/"cells_per_length": 1e300/' case.json > cells.json
expect 1 "cells.json: simulation.cells_per_length must lie in 16..4096" -- "$koi" simulate cells.json -o s --check
sed 's/"length_m": 0.0556/"length_m": 5e+299/' case.json > huge.json
expect 1 "huge.json: body.length_m must lie in 1e-4..100 m" -- "$koi" simulate huge.json -o s --check

# 9. --check is as strict as the run.
sed 's/"cycles": 3/"cycles": 3, "domain_L": 1.5/' case.json > small_window.json
expect 1 "small_window.json: simulation.domain_L must lie in 2..100" -- "$koi" simulate small_window.json -o s --check
expect 1 "case.json: the domain height must lie between 1 L and the domain length" -- \
  "$koi" simulate case.json -o s --domain-L 3 --domain-height-L 4 --check

# 7. Up-front estimates: an astronomically long run is refused before it starts, unless --force.
sed 's/"T_s": 0.32/"T_s": 1e9/' case.json > slow.json
expect 1 "slow.json: refused before starting: the run would need" -- "$koi" simulate slow.json -o s --check
expect 0 "slow.json: parameters OK" -- "$koi" simulate slow.json -o s --check --force
out=$(timeout 20 "$koi" simulate slow.json -o slow_run --cells-per-length 16 2>&1); rc=$?
echo "koi simulate slow.json -> rc $rc: $out"
[ "$rc" -eq 1 ] || fail "the astronomically long run was not refused at once (rc $rc)"
[ ! -e slow_run/checkpoint.bin ] || fail "the refused run wrote a checkpoint"
expect 0 "case.json: parameters OK" -- "$koi" simulate case.json -o s --check

# 8. A truncated video says so, on stderr and in the midlines.
size=$(stat -c %s v.avi)
head -c $((size / 2)) v.avi > cut.avi
out=$("$koi" track cut.avi -o cut.json --pixels-per-metre 1500 2>&1 >/dev/null)
echo "koi track cut.avi -> $out"
case "$out" in *"warning: cut.avi: the video is truncated"*) ;; *) fail "no truncation warning on stderr" ;; esac
grep -q '"truncated":' cut.json || fail "cut.json does not record the truncation"
grep -q '"truncated":' m.json && fail "the whole video was reported truncated"

# 2. Ctrl-C: exit 130 with the checkpoint written.
"$koi" simulate case.json -o int_run --cells-per-length 96 --cycles 3 --checkpoint-every-T 100 --threads 1 > int.log 2>&1 &
pid=$!
for _ in $(seq 100); do [ -e int_run/snapshots ] && break; sleep 0.1; done
sleep 1
kill -INT "$pid"
wait "$pid"
rc=$?
echo "koi simulate, SIGINT -> rc $rc: $(cat int.log)"
[ "$rc" -eq 130 ] || fail "Ctrl-C: exit status $rc, expected 130"
[ -s int_run/checkpoint.bin ] || fail "Ctrl-C: no checkpoint written"
grep -q "interrupted; checkpoint in int_run" int.log || fail "Ctrl-C: no message"

# 8. A failed comparison is not a success: koi validate prints its table, then exits 1 naming the
# case. The Re 100 cylinder at 8 cells/D for 5 % of its time misses the published St and C_L
# (0.6 s); Taylor-Green at 32 cells per side for 10 % of its time holds its order (0.2 s).
OMP_NUM_THREADS=1 "$koi" validate cylinder-re100 --resolution 8 --duration-scale 0.05 > validate_fail.txt 2> validate_fail.err
rc=$?
echo "koi validate cylinder-re100 --resolution 8 -> rc $rc: $(cat validate_fail.err)"
[ "$rc" -eq 1 ] || fail "koi validate with a failed comparison: exit status $rc, expected 1"
grep -q "FAIL after" validate_fail.txt || fail "koi validate: the table does not say FAIL"
grep -q "cylinder-re100: a computed value lies outside its published range" validate_fail.err || fail "koi validate: no one-line error"
OMP_NUM_THREADS=1 "$koi" validate taylor-green --resolution 32 --duration-scale 0.1 > validate_pass.txt 2>&1
rc=$?
[ "$rc" -eq 0 ] && grep -q "PASS after" validate_pass.txt || fail "koi validate taylor-green: exit status $rc on a passing comparison"

[ "$status" -eq 0 ] && echo "all safety probes passed"
exit $status
