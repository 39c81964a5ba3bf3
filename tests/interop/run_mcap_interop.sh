#!/usr/bin/env bash
# The MCAP interoperability test (ctest: mcap_interop, label interop): writes sample MCAP files
# with mcap_sample (zstd with one chunk and with many, lz4, uncompressed) and checks each with
# the npm readers Foxglove uses (check_mcap.mjs).
#
#   run_mcap_interop.sh MCAP_SAMPLE SOURCE_DIR BINARY_DIR
#
# The npm packages install with `npm ci` from SOURCE_DIR's package-lock.json into
# BINARY_DIR/npm (npm_readers.sh): when node, npm or the registry is missing, the test is
# skipped (exit 77) unless VOREX_REQUIRE_INTEROP is set, when it fails.
set -euo pipefail

sample=$1
src=$2
bin=$3
npm_dir=$bin/npm

test_name=mcap_interop
# shellcheck source=npm_readers.sh
source "$src/npm_readers.sh"
install_readers "$src" "$npm_dir"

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
