# Sourced by every interop test script (tests/interop, tests/interop_ws, tests/browser): the npm
# packages of a test's folder (its package-lock.json) installed once with `npm ci` into NPM_DIR,
# and the skip rule.
#
#   test_name=NAME; source npm_readers.sh; install_readers SOURCE_DIR NPM_DIR
#
# When node or npm is missing, or the install fails (no registry), the test is skipped (exit 77)
# unless VOREX_REQUIRE_INTEROP is set, when it fails. The packages are reused while the lock is
# unchanged. The .mjs scripts of SOURCE_DIR are copied beside node_modules (ES modules resolve
# packages from the script's own folder).

skip() {
  if [[ -n ${VOREX_REQUIRE_INTEROP:-} ]]; then
    echo "$test_name: FAILED: $1 (VOREX_REQUIRE_INTEROP is set)" >&2
    exit 1
  fi
  echo "$test_name: SKIPPED: $1; set VOREX_REQUIRE_INTEROP=1 to make this a failure" >&2
  exit 77
}

install_readers() {
  local src=$1 npm_dir=$2
  command -v node >/dev/null || skip "node is not installed (deploy/install-deps.sh)"
  command -v npm >/dev/null || skip "npm is not installed (deploy/install-deps.sh)"
  mkdir -p "$npm_dir"
  # One install at a time: the interop tests may run in parallel (ctest -j).
  exec 9>"$npm_dir/.install-lock"
  flock 9
  if ! cmp -s "$src/package-lock.json" "$npm_dir/.installed-lock" || [[ ! -d $npm_dir/node_modules ]]; then
    cp "$src/package.json" "$src/package-lock.json" "$npm_dir/"
    rm -f "$npm_dir/.installed-lock"
    if ! (cd "$npm_dir" && timeout 300 npm ci --ignore-scripts --no-audit --no-fund \
            --loglevel=error >npm-ci.log 2>&1); then
      tail -5 "$npm_dir/npm-ci.log" >&2 || true
      skip "npm ci of $src/package-lock.json failed (is the npm registry reachable?)"
    fi
    cp "$src/package-lock.json" "$npm_dir/.installed-lock"
  fi
  cp "$src"/*.mjs "$npm_dir/"
  flock -u 9
}
