#!/usr/bin/env bash
# Render a qpbench report in headless Chromium (Debian's package `chromium`) and save a
# screenshot of the whole page, full height.
#   [WIDTH=1400] scripts/screenshot_report.sh [REPORT_DIR] [OUT.png]
# Chromium draws a window of MAX_HEIGHT pixels; the blank bottom below the page is then cut
# off (Pillow, which matplotlib brings). The flags keep Chromium off the network (the page
# needs none: everything is embedded).
set -euo pipefail
report_dir=${1:-results/report}
out=${2:-$report_dir/screenshot.png}
max_height=${MAX_HEIGHT:-40000}
width=${WIDTH:-1280}
python=${PYTHON:-.venv/bin/python}
browser=$(command -v chromium || command -v chromium-browser || true)
if [ -z "$browser" ]; then
    # No browser: lay the page out for print with WeasyPrint and render the pages with PDFium
    # (pip install qpbench[dev]); no sticky navigation there, but every section as a reader sees it.
    if "$python" -c "import weasyprint, pypdfium2" 2>/dev/null; then
        "$python" - "$report_dir/index.html" "$out" <<'PY'
import sys

import pypdfium2
import weasyprint
from PIL import Image

html, out = sys.argv[1], sys.argv[2]
pdf = pypdfium2.PdfDocument(weasyprint.HTML(html).write_pdf())
pages = [pdf[i].render(scale=1.3).to_pil() for i in range(len(pdf))]
sheet = Image.new("RGB", (max(p.width for p in pages), sum(p.height for p in pages)), "white")
top = 0
for page in pages:
    sheet.paste(page, (0, top))
    top += page.height
sheet.save(out)
print(f"{out}: {len(pages)} pages, {sheet.width} x {sheet.height} px (print layout, WeasyPrint)")
PY
        exit 0
    fi
    echo "chromium not found: apt-get install chromium (or pip install qpbench[dev] for a print-layout render)" >&2
    exit 2
fi
profile=$(mktemp -d)
trap 'rm -rf "$profile"' EXIT
"$browser" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --user-data-dir="$profile" --hide-scrollbars --window-size="$width","$max_height" \
    --screenshot="$(realpath -m "$out")" "file://$(realpath "$report_dir")/index.html" 2>/dev/null
"$python" - "$out" <<'PY'
import sys
from PIL import Image, ImageChops

path = sys.argv[1]
image = Image.open(path).convert("RGB")
blank = Image.new("RGB", image.size, image.getpixel((image.width - 1, image.height - 1)))
box = ImageChops.difference(image, blank).getbbox()
if box:
    image.crop((0, 0, image.width, min(image.height, box[3] + 40))).save(path)
print(f"{path}: {image.width} x {min(image.height, box[3] + 40) if box else image.height} px")
PY
echo "wrote $out"
