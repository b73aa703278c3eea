#!/usr/bin/env bash
# Installs what building and testing ferrobase needs on a fresh Debian 12 machine that has only the
# Rust toolchain, and nothing that is already there. Safe to run again.
set -euo pipefail

# Debian packages the build and the tests need (none yet beyond the Rust toolchain; the ROS 1
# interop tests and the opencv crate add theirs here).
PACKAGES=()

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing Debian packages: ${missing[*]}" >&2
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}"
fi

command -v cargo >/dev/null || { echo "setup: cargo is not on PATH; install the Rust toolchain first" >&2; exit 1; }
rustup component list --installed 2>/dev/null | grep -q '^clippy' || rustup component add clippy rustfmt >/dev/null 2>&1 || true

# Vision data for MACK (weights, evaluation photos, ImageNet class names), checksummed.
"$(dirname "$0")/fetch_vision.sh"
