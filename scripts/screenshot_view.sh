#!/usr/bin/env bash
# Make docs/operator_view.png: the operator view (tipover view) in headless Chromium, mid-lift
# of the pick_and_place scenario (the first page that shows DANGER), 1280 x 800 CSS pixels.
# It is the browser test tests/integration/test_view.py, which saves the page when
# TIPOVER_VIEW_SCREENSHOT names a file; it needs scripts/setup.sh to have run (chromium too).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OUT="${1:-$ROOT/docs/operator_view.png}"
cd "$ROOT"
set +u  # the colcon overlay's setup reads unset variables
# shellcheck source=/dev/null
source scripts/env.sh
set -u
TIPOVER_VIEW_SCREENSHOT="$(realpath -m "$OUT")" TIPOVER_REQUIRE_ROS=1 python -m pytest \
    tests/integration/test_view.py -k follows_the_predictor -q -p no:cacheprovider
echo "screenshot: $OUT"
