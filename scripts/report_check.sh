#!/bin/sh
# Opens a sweep report in headless Chromium, offline, and checks that it loads
# with no console errors, makes no request other than data: URIs, and that
# every image decodes (naturalWidth > 0).
#   scripts/report_check.sh DIR/report.html [screenshot.png]
# Exit 0: fine; 1: a check failed (listed on stderr); 77: chromium not found
# (set CHROMIUM=/path/to/chromium, or apt-get install chromium).
#
# The page is checked through a copy with a probe script put first in <head>
# (error listeners must exist before the images load); Chromium's own console
# messages come from --enable-logging=stderr.
set -u
report=${1:?usage: report_check.sh REPORT.html [screenshot.png]}
screenshot=${2:-}
chromium=${CHROMIUM:-$(command -v chromium || command -v chromium-browser || true)}
if [ -z "$chromium" ] || [ ! -x "$chromium" ]; then
  echo "report_check: chromium not found (apt-get install chromium, or set CHROMIUM)" >&2
  exit 77
fi
[ -f "$report" ] || { echo "report_check: $report: no such file" >&2; exit 1; }

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cat > "$work/probe.html" <<'PROBE'
<script>
// Markers are split ("REPORT" + "-CHECK") so that only the result carries them.
window.__errors = [];
window.addEventListener("error", function (e) {
  var t = e.target && e.target.tagName ? e.target.tagName + " " + (e.target.alt || "") : "";
  window.__errors.push("error event: " + (e.message || t));
}, true);
var __consoleError = console.error;
console.error = function () { window.__errors.push("console.error: " + Array.prototype.join.call(arguments, " ")); __consoleError.apply(console, arguments); };
window.addEventListener("load", function () {
  var imgs = Array.prototype.slice.call(document.images), broken = [];
  imgs.forEach(function (im, k) { if (!im.complete || im.naturalWidth === 0) broken.push(k + ": " + im.alt); });
  var external = performance.getEntriesByType("resource").map(function (r) { return r.name; })
      .filter(function (n) { return n.indexOf("data:") !== 0; });
  var pre = document.createElement("pre");
  pre.id = "report-check";
  pre.textContent = "REPORT" + "-CHECK images=" + imgs.length + " broken=" + broken.length + " external=" + external.length +
      " errors=" + window.__errors.length + "\n" + broken.concat(external, window.__errors).join("\n") + "\nEND" + "-CHECK";
  document.body.appendChild(pre);
});
</script>
PROBE
# The probe goes right after <head>.
sed "/<head>/r $work/probe.html" "$report" > "$work/page.html"

# $flags is split into words, so no path goes in it (TMPDIR or the report's folder may hold a space).
flags="--headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking \
--disable-component-update --disable-sync --host-resolver-rules=MAP*~NOTFOUND"
# A path as a file:// URL: the characters a URL reads otherwise, percent-encoded.
file_url() { printf 'file://%s' "$1" | sed 's/%/%25/g; s/ /%20/g; s/#/%23/g; s/?/%3F/g'; }
# shellcheck disable=SC2086
"$chromium" $flags --user-data-dir="$work/profile" --enable-logging=stderr --v=0 --virtual-time-budget=10000 \
  --dump-dom "$(file_url "$work/page.html")" > "$work/dom.html" 2> "$work/chromium.log"
status=0
result=$(sed -n "/REPORT-CHECK/,/END-CHECK/p" "$work/dom.html" | sed "s/.*REPORT-CHECK/REPORT-CHECK/; s/END-CHECK.*/END-CHECK/")
if [ -z "$result" ]; then
  echo "report_check: the page did not finish loading (no probe result); chromium said:" >&2
  tail -20 "$work/chromium.log" >&2
  exit 1
fi
echo "$result" | head -1
echo "$result" | head -1 | grep -q "broken=0 external=0 errors=0" || { echo "$result" >&2; status=1; }
# Console messages of the page as Chromium logs them: INFO:CONSOLE(line)] "text", source: ...
if grep -E 'CONSOLE\(' "$work/chromium.log" | grep -v 'REPORT-CHECK' > "$work/console.txt" && [ -s "$work/console.txt" ]; then
  echo "report_check: console messages:" >&2
  cat "$work/console.txt" >&2
  status=1
fi
images=$(echo "$result" | head -1 | sed -n 's/.*images=\([0-9]*\).*/\1/p')
[ "${images:-0}" -gt 0 ] || { echo "report_check: the report has no image" >&2; status=1; }
if [ -n "$screenshot" ] && [ "$status" -eq 0 ]; then
  # shellcheck disable=SC2086
  "$chromium" $flags --user-data-dir="$work/profile" --screenshot="$screenshot" --window-size=1200,3000 \
    "$(file_url "$(realpath "$report")")" \
    > /dev/null 2>&1 || { echo "report_check: screenshot failed" >&2; status=1; }
fi
exit $status
