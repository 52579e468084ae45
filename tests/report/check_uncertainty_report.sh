#!/usr/bin/env bash
# Issue 17's check of a `koi run --verify --ensemble N` report in headless Chromium, on the
# rendered DOM (not the HTML source): a probe script in a copy of the page reads what the browser
# built and writes it into the DOM, which --dump-dom returns. Per simulated bout, every predicted
# number of the uncertainty table carries a discretization cell and a "± … (N members)" fit cell;
# the summary carries "(fit)" and the discretization beside the predicted speed and turn; the
# agreement table decides every row; both across-bouts plots (their SVG, decoded in the page)
# say that every bout has a predicted bar with both parts; the trajectory figure has the N
# members; every image decodes and the page logs no error. Screenshots of the first screen and
# of the whole page are kept in WORK_DIR.
# Usage: check_uncertainty_report.sh RUN_DIR WORK_DIR MEMBERS. Exit 77 (skipped) without chromium.
set -euo pipefail
run=$1 work=$2 members=$3
source "$(dirname "$0")/chromium_lib.sh"
chromium_find
rm -rf "$work"
mkdir -p "$work"

probe='function txt(e){return e?e.textContent.replace(/\s+/g," ").trim():""}
function svgOf(id){var f=document.getElementById(id);var im=f&&f.querySelector("img");if(!im)return "";
var s=im.getAttribute("src")||"";var k=s.indexOf("base64,");return k<0?"":new TextDecoder().decode(Uint8Array.from(atob(s.slice(k+7)),function(c){return c.charCodeAt(0)}))}
function sectionOf(el){var e=el;while(e&&!(e.tagName==="H2"&&/^bout-/.test(e.id)))e=e.previousElementSibling;return e?e.id.slice(5):"?"}
window.addEventListener("load",function(){var out=[];
var im=Array.prototype.slice.call(document.images);var ok=im.filter(function(i){return i.complete&&i.naturalWidth>0}).length;
out.push("images="+im.length+" decoded="+ok+" errors="+errs.length+" ["+errs.join("; ")+"]");
document.querySelectorAll("table.uncertainty").forEach(function(t){var rows=t.querySelectorAll("tr[data-quantity]");
var disc=0,discNa=0,fit=0,sens=0,bad=[];rows.forEach(function(r){var c=r.cells;var d=txt(c[2]),f=txt(c[4]),s=txt(c[5]),v=txt(c[1]);
if(/^± [0-9.e+-]+/.test(d))disc++;else if(/not estimated/.test(d)&&txt(c[3]).length>0)discNa++;else bad.push(r.dataset.quantity+":disc="+d);
if(new RegExp("^± [0-9.e+-]+ \\(.* … .*, "+MEMBERS+" members\\)$").test(f))fit++;else bad.push(r.dataset.quantity+":fit="+f);
if(/^± |not measured/.test(s))sens++;if(!/^-?[0-9]/.test(v))bad.push(r.dataset.quantity+":value="+v)});
out.push("table bout="+sectionOf(t)+" rows="+rows.length+" disc="+disc+" disc_not_estimated="+discNa+" fit="+fit+" sens_cells="+sens+" bad=["+bad.join("; ")+"]")});
var st=document.getElementById("summary");var sc=0,sf=0,sd=0;if(st)st.querySelectorAll("tr").forEach(function(r,i){if(i===0||r.cells.length<9)return;sc++;
[6,8].forEach(function(k){var x=txt(r.cells[k]);if(/\(fit\)/.test(x))sf++;if(/discretization of /.test(x))sd++})});
out.push("summary bouts="+sc+" fit_cells="+sf+" disc_cells="+sd);
var ag=document.getElementById("agreement");var n=0,dec=0,und=0,noinc=0;if(ag)ag.querySelectorAll("tr").forEach(function(r,i){if(i===0)return;n++;var v=txt(r.cells[6]);
if(/^(agree|differ)/.test(v))dec++;if(/not decided/.test(v))und++;if(/not included/.test(v))noinc++});
out.push("agreement rows="+n+" decided="+dec+" undecided="+und+" without_gci="+noinc);
["fig-across_speed","fig-across_turning"].forEach(function(id){var s=svgOf(id);var m=s.match(/predicted bars:[^<]*/);
out.push("across "+id+" note=["+(m?m[0]:"")+"]")});
var tj=svgOf("fig-bout_bout00_trajectory");var mm=tj.match(/fit ensemble, [0-9]+ members/);out.push("trajectory band=["+(mm?mm[0]:"")+"]");
var d=document.createElement("pre");d.id="probe";d.textContent=out.join("\n");document.body.appendChild(d)});'
probe=${probe//MEMBERS/$members}
chromium_probe "$run/report.html" "$chromium_error_listener$probe" "$work"
chromium_screenshot "$run/report.html" "$work/report_first_screen.png" 1280,900 "$work/console_screenshot.log"
chromium_screenshot "$run/report.html" "$work/report_page.png" 1280,7000 "$work/console_page.log"

sed -n '/<pre id="probe">/,/<\/pre>/p' "$work/dom.html" | sed 's/<[^>]*>//g; s/&amp;/\&/g' > "$work/probe.txt"
echo "probe:"; cat "$work/probe.txt"
status=0
f() { echo "FAIL: $*"; status=1; }
[ -s "$work/probe.txt" ] || f "the probe did not run (page did not load?)"
read -r images decoded errors <<<"$(sed -nE 's/^images=([0-9]+) decoded=([0-9]+) errors=([0-9]+).*/\1 \2 \3/p' "$work/probe.txt")"
[ "${images:-0}" -gt 0 ] && [ "${decoded:-x}" = "${images:-y}" ] || f "${decoded:-?} of ${images:-?} images decoded"
[ "${errors:-1}" = 0 ] || f "page errors"
if chromium_console_errors "$work"; then f "console errors (above)"; fi

# Every simulated bout has the table; each of its rows a fit interval of the N members and a
# discretization cell that is a ± or says why not (its convergence cell names the kind).
tables=$(grep -c '^table ' "$work/probe.txt" || true)
bouts=$(find "$run/bouts" -mindepth 2 -maxdepth 2 -name sim -type d | while read -r s; do [ -s "$s/result.json" ] && echo x; done | wc -l)
[ "$tables" -ge 1 ] && [ "$tables" = "$bouts" ] || f "$tables uncertainty tables for $bouts simulated bouts"
while read -r line; do
  rows=$(sed -E 's/.* rows=([0-9]+).*/\1/' <<<"$line") fit=$(sed -E 's/.* fit=([0-9]+).*/\1/' <<<"$line")
  disc=$(sed -E 's/.* disc=([0-9]+).*/\1/' <<<"$line") na=$(sed -E 's/.* disc_not_estimated=([0-9]+).*/\1/' <<<"$line")
  sens=$(sed -E 's/.* sens_cells=([0-9]+).*/\1/' <<<"$line")
  [ "$rows" -ge 7 ] || f "only $rows predicted numbers in: $line"
  [ "$fit" = "$rows" ] || f "not every predicted number has its fit interval of $members members: $line"
  [ "$disc" -ge 1 ] && [ $((disc + na)) = "$rows" ] || f "not every predicted number has a discretization cell: $line"
  [ "$sens" = "$rows" ] || f "sensitivity cells missing: $line"
  grep -q 'bad=\[\]' <<<"$line" || f "malformed cells: $line"
done < <(grep '^table ' "$work/probe.txt")

read -r sb sf sd <<<"$(sed -nE 's/^summary bouts=([0-9]+) fit_cells=([0-9]+) disc_cells=([0-9]+)/\1 \2 \3/p' "$work/probe.txt")"
[ "${sb:-0}" -ge 1 ] || f "no compared bout in the summary table"
[ "${sf:-0}" = $((2 * ${sb:-0})) ] || f "the summary's predicted speed and turn lack '(fit)' ($sf of $((2 * ${sb:-0})))"
[ "${sd:-0}" = $((2 * ${sb:-0})) ] || f "the summary's predicted speed and turn lack their discretization ($sd of $((2 * ${sb:-0})))"

read -r an ad au <<<"$(sed -nE 's/^agreement rows=([0-9]+) decided=([0-9]+) undecided=([0-9]+).*/\1 \2 \3/p' "$work/probe.txt")"
[ "${an:-0}" = $((2 * ${sb:-0})) ] || f "agreement table: ${an:-0} rows for ${sb:-0} bouts"
[ "${ad:-0}" = "${an:-x}" ] && [ "${au:-1}" = 0 ] || f "agreement table: ${ad:-0} of ${an:-0} rows decided"

for id in fig-across_speed fig-across_turning; do
  note=$(sed -nE "s/^across $id note=\[(.*)\]/\1/p" "$work/probe.txt")
  [ -n "$note" ] || f "$id: no predicted-bar note in the plot"
  grep -q "none\|GCI only" <<<"$note" && f "$id: a bout without a fit-propagated predicted bar: $note"
done
# Where every bout's verification.json has a U_a band (a coarse grid may leave it divergent), the
# speed plot's bars must hold both parts.
banded=0
for v in "$run"/bouts/*/sim/verification.json; do
  [ -s "$v" ] && sed -n '/"U_a_L_per_T": {/,/}/p' "$v" | grep -Eq '"band_abs": *-?[0-9]' && banded=$((banded + 1))
done
if [ "$banded" = "${sb:-0}" ]; then
  grep -q "^across fig-across_speed note=\[predicted bars: fit + GCI in ${sb:-0} of ${sb:-0} bouts\]" "$work/probe.txt" ||
    f "the speed plot's bars are not fit + GCI for every bout"
fi
grep -q "^trajectory band=\[fit ensemble, $members members\]" "$work/probe.txt" || f "the trajectory figure lacks the $members members"
for p in report_first_screen.png report_page.png; do [ -s "$work/$p" ] || f "no screenshot $p"; done
[ "$status" = 0 ] && echo "uncertainty report checks passed; screenshots in $work"
exit $status
