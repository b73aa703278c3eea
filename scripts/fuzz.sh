#!/usr/bin/env bash
# Runs every fuzz target of fuzz/ (cargo-fuzz on the stable toolchain, `--sanitizer none`) for a
# short time each, from the committed corpus (fuzz/corpus/<target>/, read only: new inputs go to a
# scratch folder, and crashes to fuzz/artifacts/<target>/).
#
#   scripts/fuzz.sh [SECONDS_PER_TARGET (default 60)] [TARGET...]
#
# Each run is bounded in memory (-rss_limit_mb, -malloc_limit_mb), per input (-timeout) and in
# total (-max_total_time); what one input may allocate is also bounded by the targets themselves
# (fuzz/src/alloc.rs), linear in the input's size. Installs cargo-fuzz from the crate registry
# when it is missing. Exits non-zero if any target found a crash.
set -euo pipefail
cd "$(dirname "$0")/.."
secs="${1:-60}"
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(xmlrpc http_head tcpros ros_msgs pth rosyaml map_image action_ops)
fi
if ! cargo fuzz --version >/dev/null 2>&1; then
  echo "fuzz: installing cargo-fuzz from the crate registry" >&2
  cargo install cargo-fuzz --locked
fi
export CARGO_TARGET_DIR="${FUZZ_TARGET_DIR:-$PWD/target/fuzz}"
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
cd fuzz
echo "== fuzz: building the targets"
cargo fuzz build --sanitizer none --release
failed=()
for t in "${targets[@]}"; do
  echo "== fuzz: $t for ${secs} s"
  mkdir -p "$scratch/$t" "artifacts/$t"
  if ! cargo fuzz run --sanitizer none --release "$t" "$scratch/$t" "corpus/$t" -- \
      -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=1024 \
      -max_len=65536 -artifact_prefix="artifacts/$t/" -print_final_stats=1 2>"$scratch/$t.log"; then
    failed+=("$t")
    tail -n 40 "$scratch/$t.log" >&2
  fi
  grep -E "^stat::(number_of_executed_units|peak_rss_mb)|^#[0-9]+.*DONE" "$scratch/$t.log" || true
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: crashes in ${failed[*]} (inputs under fuzz/artifacts/)" >&2
  exit 1
fi
echo "fuzz: no crash in ${targets[*]}"
