#!/usr/bin/env bash
# The main job: the embedded simulator's office floor, three goals (conference room, kitchen,
# office 3) driven by the whole stack (map, costmaps, planner, DWA, move_base executive);
# progress per goal, a summary, and demo.png with the costmap, plan, driven path and people.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo run --release --quiet -- demo --png demo.png
echo "wrote demo.png (navigation), demo-fetch.png (fetch) and demo-learned.png (hazards the laser cannot see)"
