#!/usr/bin/env bash
# The main job: builds the global costmap of the shipped office map with the tutorial parameters and
# renders it to office_costmap.png (rviz's costmap colours).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo run --release --quiet -- costmap --map maps/office.yaml \
  --params launch/params/costmap_common_params.yaml --params launch/params/global_costmap_params.yaml \
  --png office_costmap.png
echo "wrote office_costmap.png"
