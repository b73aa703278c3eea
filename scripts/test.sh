#!/usr/bin/env bash
# Runs every check and test of ferrobase: formatting, clippy (-D warnings) with and without the ROS
# bridge, the docs (-D warnings), and the whole test suite (unit, integration, asset, layering, CLI and
# ROS interop tests) in the one release profile the project builds with.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
export CARGO_TERM_COLOR=never
echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy (-D warnings)"
cargo clippy --release --all-targets -- -D warnings
echo "== cargo clippy without the ROS bridge (--no-default-features; the ROS tests need feature ros1)"
cargo clippy --release --no-default-features --all-targets -- -D warnings
echo "== cargo doc (-D warnings)"
RUSTDOCFLAGS="-D warnings" cargo doc --release --no-deps
echo "== default MACK knowledge (built from the shipped set when absent)"
cargo build --release
target/release/ferrobase mack build
echo "== fetch knowledge (the MACK photos and the knowledge-split stamps; built when absent or stale)"
target/release/ferrobase mack build --set fetch
target/release/ferrobase mack build --set fetch --encoder crop
echo "== cargo test"
cargo test --release -- --test-threads=2
