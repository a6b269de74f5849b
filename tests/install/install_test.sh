#!/usr/bin/env bash
# Installs the build into a temporary prefix and serves from there: P/bin/bh4-teleop must
# find its page, its hand and the page's npm packages under P/share/bh4-teleop alone.
#   install_test.sh BUILD_DIR
set -euo pipefail
build_dir="$1"
prefix="$(mktemp -d)"
log="$prefix/serve.log"
cleanup() {
  [ -n "${server:-}" ] && kill "$server" 2>/dev/null && wait "$server" 2>/dev/null || true
  rm -rf "$prefix"
}
trap cleanup EXIT
cmake --install "$build_dir" --prefix "$prefix" >/dev/null
[ -x "$prefix/bin/bh4-teleop" ] || { echo "FAIL: no $prefix/bin/bh4-teleop"; exit 1; }
# No source tree to fall back on: run from an empty folder with BH4_TELEOP_DATA unset.
(cd "$prefix" && exec env -u BH4_TELEOP_DATA "$prefix/bin/bh4-teleop" serve --port 0 --token t >"$log" 2>&1) &
server=$!
port=""
for _ in $(seq 1 200); do
  port="$(sed -n 's/.* on 127\.0\.0\.1:\([0-9]*\).*/\1/p' "$log" | head -1)"
  [ -n "$port" ] && break
  kill -0 "$server" 2>/dev/null || { echo "FAIL: serve exited:"; cat "$log"; exit 1; }
  sleep 0.05
done
[ -n "$port" ] || { echo "FAIL: serve printed no port"; cat "$log"; exit 1; }
base="http://127.0.0.1:$port"
check() {  # check PATH NEEDLE: GET PATH is 200 and its body holds NEEDLE
  local body
  body="$(curl -sf "$base$1")" || { echo "FAIL: GET $1"; exit 1; }
  grep -q -- "$2" <<<"$body" || { echo "FAIL: GET $1 lacks '$2'"; exit 1; }
  echo "ok: GET $1"
}
check / "<html"
check /js/main.js "import"
check /node_modules/three/build/three.module.js "REVISION"
check /api/v1/robot/urdf "<robot"
echo "install test passed: $prefix/bin/bh4-teleop served its page and hand"
