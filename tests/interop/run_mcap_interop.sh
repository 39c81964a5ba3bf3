#!/usr/bin/env bash
# The MCAP interoperability test (ctest: mcap_interop, label interop): writes sample MCAP files
# with mcap_sample (zstd with one chunk and with many, lz4, uncompressed) and checks each with
# the npm readers Foxglove uses (check_mcap.mjs).
#
#   run_mcap_interop.sh MCAP_SAMPLE SOURCE_DIR BINARY_DIR
#
# The npm packages install with `npm ci` from SOURCE_DIR's package-lock.json into
# BINARY_DIR/npm, once per lock file (reused while the lock is unchanged). When node or npm is
# missing, or the install fails (no registry), the test is skipped (exit 77) unless
# VOREX_REQUIRE_INTEROP is set, when it fails.
set -euo pipefail

sample=$1
src=$2
bin=$3
npm_dir=$bin/npm

skip() {
  if [[ -n ${VOREX_REQUIRE_INTEROP:-} ]]; then
    echo "mcap_interop: FAILED: $1 (VOREX_REQUIRE_INTEROP is set)" >&2
    exit 1
  fi
  echo "mcap_interop: SKIPPED: $1; set VOREX_REQUIRE_INTEROP=1 to make this a failure" >&2
  exit 77
}

command -v node >/dev/null || skip "node is not installed (deploy/install-deps.sh)"
command -v npm >/dev/null || skip "npm is not installed (deploy/install-deps.sh)"

mkdir -p "$npm_dir"
if ! cmp -s "$src/package-lock.json" "$npm_dir/.installed-lock" || [[ ! -d $npm_dir/node_modules ]]; then
  cp "$src/package.json" "$src/package-lock.json" "$npm_dir/"
  rm -f "$npm_dir/.installed-lock"
  if ! (cd "$npm_dir" && timeout 300 npm ci --ignore-scripts --no-audit --no-fund \
          --loglevel=error >npm-ci.log 2>&1); then
    tail -5 "$npm_dir/npm-ci.log" >&2 || true
    skip "npm ci of tests/interop/package-lock.json failed (is the npm registry reachable?)"
  fi
  cp "$src/package-lock.json" "$npm_dir/.installed-lock"
fi
# ES modules resolve packages from the script's own folder: run it from beside node_modules.
cp "$src/check_mcap.mjs" "$npm_dir/"

work=$(mktemp -d "$bin/run.XXXXXX")
trap 'rm -rf "$work"' EXIT
status=0
for variant in "zstd 1048576" "zstd 4096" "lz4 16384" "none 65536"; do
  read -r compression chunk <<<"$variant"
  name="sample-$compression-$chunk"
  "$sample" "$work/$name.mcap" "$work/$name.json" "$compression" "$chunk"
  echo "mcap_interop: $name: $(stat -c %s "$work/$name.mcap") bytes"
  node "$npm_dir/check_mcap.mjs" "$work/$name.mcap" "$work/$name.json" || status=1
done
exit $status
