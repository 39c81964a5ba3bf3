#!/usr/bin/env bash
# The HTML report in a real browser (ctest: report_browser, label interop). Records three
# episodes of office with 2 robots in one database: one through vorexd and `vorex fleet`
# (nearest; step metrics, Voronoi cells, a map snapshot every 2 rounds) and two with `vorex sim
# --db` (cost, seeds 3 and 4); writes the report of the first run with the second's episodes
# appended (report_sample: two strategies, so the comparison is there too); counts from the
# database with sqlite3 what the report must hold; and has check_report.mjs check it in
# headless Chromium with the network off. The screenshot is left at BINARY_DIR/report.png.
#
#   run_report_browser.sh REPORT_SAMPLE VOREX VOREXD SOURCE_DIR BINARY_DIR
#
# chrome-remote-interface installs with `npm ci` from SOURCE_DIR's package-lock.json into
# BINARY_DIR/npm, once per lock file. When chromium, node, npm, sqlite3 or the package cannot
# be had, the test is skipped (exit 77) unless VOREX_REQUIRE_INTEROP is set, when it fails.
set -euo pipefail

sample=$1
vorex=$2
vorexd=$3
src=$4
bin=$5
npm_dir=$bin/npm

test_name=report_browser
# shellcheck source=../interop/npm_readers.sh
source "$src/../interop/npm_readers.sh"
chromium=${VOREX_CHROMIUM:-$(command -v chromium || true)}
[[ -n $chromium && -x $chromium ]] || skip "chromium is not installed (deploy/install-deps.sh)"
command -v sqlite3 >/dev/null || skip "sqlite3 is not installed (deploy/install-deps.sh)"
install_readers "$src" "$npm_dir"

work=$(mktemp -d "$bin/run.XXXXXX")
daemon=
cleanup() {
  if [[ -n $daemon ]]; then kill "$daemon" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT
db=$work/r.db

# Run 1: a fleet through vorexd, which stores step metrics, cells and map snapshots.
printf 'snapshot_every_steps: 2\nlog_level: warn\n' >"$work/vorexd.yaml"
"$vorexd" --config "$work/vorexd.yaml" --listen 127.0.0.1:0 --no-dds --db "$db" \
  --strategy nearest >"$work/vorexd.out" 2>"$work/vorexd.err" &
daemon=$!
address=
for _ in $(seq 100); do
  address=$(sed -n 's/^listening \(tcp:\/\/.*\)$/\1/p' "$work/vorexd.out")
  [[ -n $address ]] && break
  sleep 0.1
done
[[ -n $address ]] || { cat "$work/vorexd.err" >&2; echo "report_browser: vorexd did not start" >&2; exit 1; }
"$vorex" fleet --server "$address" --world office --robots 2 --seed 3 >"$work/fleet.out"
# The daemon stores the episode's end once it has handled the robots' Bye.
for _ in $(seq 100); do
  [[ $(sqlite3 "file:$db?mode=ro" "select count(*) from episodes where status != 'running'") == 1 ]] && break
  sleep 0.1
done
kill -TERM "$daemon"
wait "$daemon"
daemon=

# Run 2: two episodes of another strategy, in process.
"$vorex" sim --db "$db" --world office --robots 2 --strategy cost --seed 3 --episodes 2 >"$work/sim.out"

"$sample" "$db" 1 "$work/report.html" 2
echo "report_browser: report $(stat -c %s "$work/report.html") bytes"

# What a report of "runs" (a SQL list) must hold, counted by SQLite itself, in the report's
# episode order, written to "$1".
expect() {
  local out=$1 runs=$2
  sqlite3 -json "file:$db?mode=ro" "
    select (row_number() over (order by e.run_id, e.episode_index)) - 1 as \"index\",
      (select count(*) from step_metrics m where m.episode_id = e.id) as metrics,
      (select count(*) from decisions d where d.episode_id = e.id and d.target_x is not null) as goals,
      (select count(*) from decisions d where d.episode_id = e.id and d.cell is not null) as cells,
      (select count(*) from map_snapshots s where s.episode_id = e.id) as snapshots,
      (select count(*) from robots r where r.episode_id = e.id) as robots
    from episodes e where e.run_id in ($runs) order by e.run_id, e.episode_index" >"$work/episodes.json"
  local strategies
  strategies=$(sqlite3 "file:$db?mode=ro" "select count(distinct coalesce(e.strategy, r.strategy))
    from episodes e join runs r on r.id = e.run_id where e.run_id in ($runs)")
  printf '{"episodes": %s, "strategies": %s}\n' "$(cat "$work/episodes.json")" "$strategies" >"$out"
  cat "$out"
}

expect "$work/expected.json" "1, 2"
node "$npm_dir/check_report.mjs" "$chromium" "$work/report.html" "$work/expected.json" \
  "$bin/report.png"

# The same checks on what `vorex export --html` writes for run 2 (the in-process episodes, with
# their pose streams, cells, step metrics and snapshots).
"$vorex" export 2 --db "$db" --html "$work/run2.html"
expect "$work/expected2.json" "2"
node "$npm_dir/check_report.mjs" "$chromium" "$work/run2.html" "$work/expected2.json" \
  "$work/run2.png"
