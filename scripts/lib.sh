# Shared by scripts/sanitize and scripts/fuzz (source it): one clang-14 build with ASan + UBSan
# and libFuzzer coverage serves both the sanitized test suite and the fuzz targets.

# configure_asan_build DIR: configures DIR (default build-asan) for that build.
configure_asan_build() {
  local dir="${1:-build-asan}" launcher=()
  command -v ccache >/dev/null 2>&1 && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  # -O0: Beast's TLS and WebSocket templates take 2.4x longer to compile at -O1 under ASan
  # (websocket_connection.cpp: 260 s against 107 s), and CI has one hour on two cores.
  CC=clang-14 CXX=clang++-14 cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_CXX_FLAGS_RELEASE="-O0 -gline-tables-only" -DTELEOP_WERROR=ON \
    -DTELEOP_SANITIZE=address,undefined -DTELEOP_FUZZ=ON "${launcher[@]}" >/dev/null
}
