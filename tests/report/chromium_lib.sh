# Sourced by the headless-Chromium checks of the report (chromium_check.sh,
# check_uncertainty_report.sh). The report has no scripts, so a check loads a copy of the page
# with a probe script that reads what the browser built and writes it into the DOM, which
# --dump-dom returns.

# The probe's first part: page errors and console.error calls collected into `errs`, registered
# before any image loads (a probe appends its own load listener after it).
chromium_error_listener='var errs=[];window.addEventListener("error",function(e){errs.push(String(e.message||(e.target&&e.target.tagName)||e.type))},true);
var ce=console.error;console.error=function(){errs.push(Array.prototype.join.call(arguments," "));ce.apply(console,arguments)};'

# Sets `browser`, or exits 77 (CTest: skipped) when chromium is not installed.
chromium_find() {
  browser=$(command -v chromium || command -v chromium-browser || true)
  if [ -z "$browser" ]; then
    echo "SKIP: chromium is not installed (Debian: apt-get install chromium)"
    exit 77
  fi
}

chromium_flags() {  # PROFILE_DIR
  printf '%s\n' --headless --no-sandbox --disable-gpu --disable-background-networking --disable-component-update \
    --disable-sync --no-first-run "--user-data-dir=$1" --enable-logging=stderr --v=0 --virtual-time-budget=15000
}

# chromium_probe PAGE PROBE_JS WORK: the DOM of PAGE with <script>PROBE_JS</script> at the top of
# its <head> (a copy beside PAGE, removed afterwards) in WORK/dom.html, the console in
# WORK/console_probe.log.
chromium_probe() {
  local page=$1 js=$2 work=$3 copy html
  copy="$(dirname "$(realpath "$page")")/probe.$$.html"
  shopt -u patsub_replacement 2>/dev/null || true  # bash 5.2 would expand "&" in the replacement
  html=$(<"$page")
  printf '%s\n' "${html/<head>/<head><script>$js</script>}" > "$copy"
  mapfile -t flags < <(chromium_flags "$work/profile")
  timeout 120 "$browser" "${flags[@]}" --dump-dom "file://$copy" > "$work/dom.html" 2> "$work/console_probe.log" || true
  rm -f "$copy"
}

# chromium_screenshot PAGE PNG WIDTH,HEIGHT LOG
chromium_screenshot() {
  local flags
  mapfile -t flags < <(chromium_flags "$(dirname "$2")/profile")
  timeout 120 "$browser" "${flags[@]}" --window-size="$3" --screenshot="$2" "file://$(realpath "$1")" > /dev/null 2> "$4" || true
}

# True when a console log of WORK holds a message (Chromium logs them as CONSOLE lines: uncaught
# errors, refused or failed loads), which on a page without scripts is a fault of the page.
chromium_console_errors() {
  grep -E 'CONSOLE|Failed to load resource|Not allowed to load' "$1"/console_*.log
}
