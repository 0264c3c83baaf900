#!/usr/bin/env bash
# Browser test of the interactive view (`shellspace render` writes DIR/view.html):
# renders a shipped example, opens the HTML from disk in headless Chromium (no
# server, no network) and checks that it drew: the page reports success in its
# title, and a screenshot of the canvas area is not blank (pixel statistics).
# Usage: check_view.sh SHELLSPACE_TOOL WORK_DIR. Exit 77 (skipped) without Chromium.
set -euo pipefail
tool=$1
work=$2
here=$(cd "$(dirname "$0")" && pwd)
chromium=${SHELLSPACE_CHROMIUM:-/usr/bin/chromium}
if [ ! -x "$chromium" ]; then
  echo "check_view: $chromium not found (Debian: apt-get install chromium); skipped"
  exit 77
fi
rm -rf "$work"
mkdir -p "$work"
"$tool" interpolate --steps 2 --quiet --out "$work/path" > /dev/null
"$tool" render "$work/path" > /dev/null
html="$work/path/view.html"
[ -s "$html" ] || { echo "check_view: $html was not written"; exit 1; }

# WebGL without a GPU: SwiftShader, Chromium's software renderer.
browse() {
  timeout 120 "$chromium" --headless --no-sandbox --disable-gpu-sandbox --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync --disable-dev-shm-usage \
    --use-gl=angle --use-angle=swiftshader --enable-unsafe-swiftshader \
    --user-data-dir="$(mktemp -d "$work/profile.XXXXXX")" --window-size=1000,700 \
    --virtual-time-budget=10000 "$@" "file://$html" 2> "$work/chromium.log"
}
browse --dump-dom > "$work/dom.html" || { echo "check_view: chromium failed:"; tail -5 "$work/chromium.log"; exit 1; }
if ! grep -q "<title>shellspace view: drawn</title>" "$work/dom.html"; then
  echo "check_view: the view did not draw:"
  grep -o '<span id="status">[^<]*' "$work/dom.html" || true
  exit 1
fi
(cd "$work" && browse --screenshot="$work/screenshot.png") || { echo "check_view: screenshot failed"; exit 1; }
# The canvas area above the control bar: several colours, a fair share of mesh pixels.
/usr/bin/python3 - "$here/image_stats.py" "$work/screenshot.png" <<'PY'
import json, subprocess, sys
stats = json.loads(subprocess.check_output(["/usr/bin/python3", sys.argv[1], sys.argv[2],
                                            "--region", "0", "0", "1000", "600"]))
print("check_view: screenshot %(width)dx%(height)d, %(colours)d colours, %(non_background).3f non-background" % stats)
ok = stats["width"] == 1000 and stats["colours"] >= 20 and stats["non_background"] > 0.02
sys.exit(0 if ok else 1)
PY
echo "check_view: passed"
