#!/usr/bin/env bash
# Installs every Debian 12 package vorex needs to build, test and run. Run as root.
# It installs only what is missing, so a second run does nothing.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build ccache pkg-config git
  # `make format` and `make test`'s format check (.clang-format)
  clang-format
  # core/: geometry, map I/O, inflation (OpenCV distance transform), PNG output
  libeigen3-dev libyaml-cpp-dev
  libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev
  # core/: the Voronoi allocator (Delaunay triangulation, exact predicates)
  libcgal-dev libgmp-dev libmpfr-dev
  # cli/ and the JSON output
  libcli11-dev nlohmann-json3-dev libspdlog-dev
  # storage/
  libsqlite3-dev sqlite3
  zlib1g-dev
  # proto/ and server/: protobuf (TCP wire), Cyclone DDS with idlc (ROS 2 wire), Boost.Asio
  protobuf-compiler libprotobuf-dev cyclonedds-dev cyclonedds-tools libboost-dev
  # client/ and server/: TLS and the keystore (`vorex keys`), OpenSSL
  libssl-dev
  # web_export/: MCAP chunk compression
  libzstd-dev liblz4-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # tests/interop/: Node.js and npm run the independent MCAP readers (npm packages from
  # tests/interop/package-lock.json). A Node.js that brings its own npm (NodeSource's, which
  # conflicts with Debian's npm package) needs no npm package.
  nodejs $(command -v npm >/dev/null || echo npm)
  # tests/browser/: headless Chromium loads the HTML report (driven over the DevTools protocol)
  chromium
  # fuzz/: Clang 14 and its runtimes (libFuzzer, ASan, UBSan: libclang_rt.fuzzer-x86_64.a)
  clang libclang-rt-14-dev
  # policy/learned/: libtorch (CPU), the only target that links it is vorex_learned
  libtorch-dev
  # BLAS for the learned policy (libtorch's matrix products are ~12x faster with it)
  libopenblas0-pthread
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]} == 0)); then
  exit 0
fi

if [[ $(id -u) -ne 0 ]]; then
  echo "install-deps: missing packages: ${missing[*]}; run this script as root" >&2
  exit 1
fi

echo "install-deps: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
