#!/usr/bin/env bash
# Installs what is missing and runs every test of FOA Lab: formatting, the sim-core dependency
# rule, clippy (native and wasm32), native tests, sim-core tests as wasm under Node, the release
# build with its size, and the real-browser end-to-end tests in headless Chromium.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
cd "$ROOT"
START=$(date +%s)
# Each step prints the disk space left where the build writes, so a run that runs out says where.
free_disk() { df -Ph "$ROOT" | awk 'NR==2 {print $4}'; }
step() { say "[$(( $(date +%s) - START ))s, $(free_disk) free] $*"; }
# A one-shot run gains nothing from incremental compilation and its caches take disk.
export CARGO_INCREMENTAL="${CARGO_INCREMENTAL:-0}"

ensure_web_tools
ensure_chromium
ensure_axe

step "cargo fmt --check"
cargo fmt --all -- --check

step "sim-core must not depend on web crates"
if cargo tree -p sim-core -e normal,build --target all --prefix none --locked \
  | grep -E '^(leptos|web-sys|js-sys|wasm-bindgen|gloo|plotters-canvas)[ -]'; then
  echo "sim-core depends on a web crate (above): keep it pure Rust" >&2
  exit 1
fi

step "clippy, native"
cargo clippy --workspace --all-targets --locked -- -D warnings
step "clippy, wasm32 (sim-core and app)"
cargo clippy -p sim-core -p app --target wasm32-unknown-unknown --locked -- -D warnings

step "native tests (unit, golden, property)"
# Property tests draw from a fixed seed so a CI run is reproducible; explore with, e.g.,
# PROPTEST_RNG_SEED=$RANDOM PROPTEST_CASES=8000 cargo test -p sim-core --test properties
export PROPTEST_RNG_SEED="${PROPTEST_RNG_SEED:-20261212}"
cargo test --workspace --exclude foa-tests --locked

step "sim-core tests (wasm, golden) compiled to wasm32, run under Node"
cargo test -p sim-core --target wasm32-unknown-unknown --test wasm --test golden --locked

step "release build with trunk"
trunk build --config "$ROOT/trunk.toml" --release
for f in dist/*.wasm; do
  raw=$(stat -c %s "$f"); gz=$(gzip -9 -c "$f" | wc -c)
  printf 'wasm size: %s raw %d KB, gzipped %d KB\n' "$(basename "$f")" $((raw / 1024)) $((gz / 1024))
  if [ "$gz" -gt $((600 * 1024)) ]; then echo "gzipped wasm exceeds 600 KB" >&2; exit 1; fi
done

step "real-browser end-to-end tests (headless Chromium)"
CHROMEDRIVER="$(command -v chromedriver)" cargo test -p foa-tests --locked -- --test-threads=1 --nocapture

step "all test steps passed in $(( $(date +%s) - START )) s; the build takes $(du -sh "${CARGO_TARGET_DIR:-$ROOT/target}" | cut -f1)"
