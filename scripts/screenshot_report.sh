#!/usr/bin/env bash
# Render a qpbench report in headless Chromium (Debian's package `chromium`) and save a screenshot.
#   scripts/screenshot_report.sh [REPORT_DIR] [OUT.png] [HEIGHT]
# The flags keep Chromium off the network (the page needs none: everything is embedded).
set -euo pipefail
report_dir=${1:-results/report}
out=${2:-$report_dir/screenshot.png}
height=${3:-4000}
browser=$(command -v chromium || command -v chromium-browser || true)
if [ -z "$browser" ]; then
    echo "chromium not found: apt-get install chromium" >&2
    exit 2
fi
profile=$(mktemp -d)
trap 'rm -rf "$profile"' EXIT
"$browser" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --user-data-dir="$profile" --hide-scrollbars --window-size=1200,"$height" \
    --screenshot="$(realpath -m "$out")" "file://$(realpath "$report_dir")/index.html" 2>/dev/null
echo "wrote $out"
