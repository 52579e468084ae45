#!/usr/bin/env bash
# Opens the report of a synthetic run folder in headless Chromium and checks that the page
# loads without console errors, that every figure is an image that decoded, and keeps a
# screenshot of the first screen. Usage: chromium_check.sh FIXTURE KOI WORK_DIR
# Exit 77 (CTest: skipped) when chromium is not installed.
set -euo pipefail
fixture=$1 koi=$2 work=$3
source "$(dirname "$0")/chromium_lib.sh"
chromium_find
rm -rf "$work"
mkdir -p "$work"
expected=$("$fixture" "$work/run")
"$koi" report "$work/run" -o "$work/run/report.html"

# The probe counts figures, decoded images and errors.
chromium_probe "$work/run/report.html" "$chromium_error_listener"'
window.addEventListener("load",function(){var im=Array.prototype.slice.call(document.images);
var ok=im.filter(function(i){return i.complete&&i.naturalWidth>0}).length;var d=document.createElement("pre");d.id="probe";
d.textContent="figures="+document.querySelectorAll("figure.koi-figure").length+" images="+im.length+" decoded="+ok+" errors="+errs.length+" ["+errs.join("; ")+"]";
document.body.appendChild(d)});' "$work"
chromium_screenshot "$work/run/report.html" "$work/report_first_screen.png" 1280,900 "$work/console_screenshot.log"

line=$(grep -o 'figures=[0-9]* images=[0-9]* decoded=[0-9]* errors=[0-9]* \[[^]]*\]' "$work/dom.html" || true)
echo "probe: ${line:-<none>} (expected $expected figures)"
status=0
[ -n "$line" ] || { echo "FAIL: the probe did not run (page did not load?)"; status=1; }
read -r figures images decoded errors <<<"$(echo "$line" | sed -E 's/figures=([0-9]+) images=([0-9]+) decoded=([0-9]+) errors=([0-9]+).*/\1 \2 \3 \4/')"
[ "${figures:-0}" = "$expected" ] || { echo "FAIL: $figures figures, expected $expected"; status=1; }
[ "${decoded:-0}" = "${images:-x}" ] && [ "${images:-0}" -ge "$expected" ] ||
  { echo "FAIL: $decoded of $images images decoded"; status=1; }
[ "${errors:-1}" = 0 ] || { echo "FAIL: page errors: $line"; status=1; }
if chromium_console_errors "$work"; then
  echo "FAIL: console errors (above)"
  status=1
fi
# The fit ensemble of bout b1 (synth_ensemble.hpp): "± … (fit)" in the tables and the agreement table.
grep -q 'id="agreement"' "$work/dom.html" || { echo "FAIL: no agreement table in the rendered page"; status=1; }
grep -q '(fit)' "$work/dom.html" || { echo "FAIL: no fit-propagated error bar in the rendered page"; status=1; }
grep -q 'fit ensemble, 4 members' "$work/run/report/bout_b1_trajectory.svg" ||
  { echo "FAIL: the trajectory figure has no ensemble band"; status=1; }
if [ ! -s "$work/report_first_screen.png" ]; then
  echo "FAIL: no screenshot written"
  status=1
else
  echo "screenshot: $work/report_first_screen.png"
fi
exit $status
