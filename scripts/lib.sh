# Shared set-up steps for scripts/serve.sh and scripts/test.sh (sourced, not run).
# Each step checks first and installs only what is missing, so running twice is cheap.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TOOLS="$ROOT/.tools"
TRUNK_VERSION="0.21.14"
BINARYEN_VERSION="132.0.0"
# axe-core, injected into the page by the accessibility test.
AXE_VERSION="4.10.2"
export PATH="$HOME/.cargo/bin:$TOOLS/binaryen/node_modules/.bin:$PATH"
export TRUNK_SKIP_VERSION_CHECK=true
export TRUNK_CONFIG="$ROOT/trunk.toml"

say() { printf '\033[1m==> %s\033[0m\n' "$*"; }

# The wasm-bindgen version the app resolved to; the CLI must match it exactly.
wasm_bindgen_version() {
  awk '/^name = "wasm-bindgen"$/ { getline; gsub(/version = |"/, ""); print; exit }' "$ROOT/Cargo.lock"
}

as_root() {
  if [ "$(id -u)" = 0 ]; then "$@"; elif command -v sudo >/dev/null; then sudo "$@"; else
    echo "need root to run: $*" >&2; return 1; fi
}

ensure_rust_target() {
  if ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
    say "adding the wasm32-unknown-unknown target"
    rustup target add wasm32-unknown-unknown
  fi
}

# Fast release profile for building tools (they are not shipped).
tool_install() {
  CARGO_PROFILE_RELEASE_LTO=false CARGO_PROFILE_RELEASE_CODEGEN_UNITS=16 cargo install "$@"
}

ensure_trunk() {
  if ! trunk --version 2>/dev/null | grep -q " $TRUNK_VERSION\$"; then
    say "installing trunk $TRUNK_VERSION (a few minutes, once)"
    tool_install trunk --version "=$TRUNK_VERSION" --locked
  fi
}

ensure_wasm_bindgen() {
  local v
  v="$(wasm_bindgen_version)"
  [ -n "$v" ] || { echo "no wasm-bindgen in Cargo.lock" >&2; return 1; }
  if ! wasm-bindgen --version 2>/dev/null | grep -q " $v\$" \
    || ! command -v wasm-bindgen-test-runner >/dev/null; then
    say "installing wasm-bindgen-cli $v (a few minutes, once)"
    tool_install wasm-bindgen-cli --version "=$v" --locked \
      || tool_install wasm-bindgen-cli --version "=$v"
  fi
}

# Debian's binaryen is too old (its output fails at start-up); use the npm build.
ensure_wasm_opt() {
  if ! wasm-opt --version 2>/dev/null | grep -q "version ${BINARYEN_VERSION%%.*}"; then
    say "installing wasm-opt (binaryen $BINARYEN_VERSION from npm)"
    mkdir -p "$TOOLS/binaryen"
    npm install --prefix "$TOOLS/binaryen" --no-audit --no-fund --loglevel=error \
      "binaryen@$BINARYEN_VERSION"
  fi
}

# The accessibility test's axe-core, from npm, into .tools (the test reads it from there).
ensure_axe() {
  local js="$TOOLS/axe-core/node_modules/axe-core/axe.min.js"
  if ! [ -f "$js" ] || ! grep -q "axe v$AXE_VERSION" "$js"; then
    say "installing axe-core $AXE_VERSION from npm"
    mkdir -p "$TOOLS/axe-core"
    npm install --prefix "$TOOLS/axe-core" --no-audit --no-fund --loglevel=error \
      "axe-core@$AXE_VERSION"
  fi
}

ensure_chromium() {
  if ! command -v chromium >/dev/null || ! command -v chromedriver >/dev/null; then
    say "installing Debian's chromium and chromium-driver"
    as_root apt-get update -qq
    as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium chromium-driver
  fi
}

ensure_crates() {
  ( cd "$ROOT" && cargo fetch --locked -q )
}

ensure_web_tools() {
  ensure_rust_target
  ensure_crates
  ensure_trunk
  ensure_wasm_bindgen
  ensure_wasm_opt
}
