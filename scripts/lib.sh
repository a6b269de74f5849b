# Shared by scripts/sanitize and scripts/fuzz (source it): one clang-14 build with ASan + UBSan
# and libFuzzer coverage serves both the sanitized test suite and the fuzz targets.

# configure_asan_build DIR: configures DIR (default build-asan) for that build.
configure_asan_build() {
  local dir="${1:-build-asan}" launcher=()
  command -v ccache >/dev/null 2>&1 && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  # TELEOP_NET_O0: the network library and its tests at -O0, everything else at -O1. Beast's
  # TLS and WebSocket templates take 2.4x longer to compile at -O1 under ASan
  # (websocket_connection.cpp: 260 s against 107 s); Eigen and the fuzz targets need -O1 to
  # run at speed (at -O0 the config target managed 8 inputs in 5 s).
  CC=clang-14 CXX=clang++-14 cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_CXX_FLAGS_RELEASE="-O1 -gline-tables-only" -DTELEOP_NET_O0=ON -DTELEOP_WERROR=ON \
    -DTELEOP_SANITIZE=address,undefined -DTELEOP_FUZZ=ON "${launcher[@]}" >/dev/null
}
