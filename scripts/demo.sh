#!/usr/bin/env bash
# The main job (make demo): the paper's pick-and-place through simulator, predictor, scenario
# player and recorder as separate ROS 2 processes, then the recorded bag evaluated offline and
# the offline figure of the run. Everything lands in runs/<scenario>_<time>/.
set -eo pipefail  # not -u: the colcon setup scripts read unset variables
cd "$(dirname "${BASH_SOURCE[0]}")/.."
# shellcheck source=/dev/null
source scripts/env.sh
scenario="${1:-pick_and_place}"
out="runs/${scenario}_$(date +%Y%m%d_%H%M%S)"
mkdir -p "$out"
tipover run --scenario "$scenario" --record "$out/bag"
echo
echo "== the recorded bag, evaluated offline (times from the bag's first message)"
tipover evaluate "$out/bag" --output "$out/bag_evaluated" --no-progress
echo
echo "== the live predictor reproduced offline from the inputs it had (exact comparison)"
tipover evaluate "$out/bag" --inputs recorded --no-output --no-progress --compare \
  | sed -n '/^compared/,$p'
echo
echo "== the same scenario offline (no DDS; times from the script's start), with the rigid-contact model beside it"
tipover simulate "$scenario" --plot "$out/$scenario.png" --csv "$out/$scenario.csv"
echo
echo "outputs in $out/"
