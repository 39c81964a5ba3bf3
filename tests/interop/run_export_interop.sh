#!/usr/bin/env bash
# The `vorex export --mcap` interoperability test (ctest: export_interop, label interop): three
# simulated episodes recorded with `vorex sim --db` (one with --record-scans, one of `voronoi`,
# whose geodesic cells are /<robot>/cell_grid), exported with
# `vorex export`, read and validated by the npm readers Foxglove uses and their values checked
# against the database (check_export.mjs; the expected values are dumped with the sqlite3 shell,
# not by vorex).
#
#   run_export_interop.sh VOREX SOURCE_DIR BINARY_DIR
#
# npm packages: see npm_readers.sh (skipped, exit 77, without node, npm or the registry unless
# VOREX_REQUIRE_INTEROP is set).
set -euo pipefail

vorex=$1
src=$2
bin=$3
npm_dir=$bin/npm

test_name=export_interop
# shellcheck source=npm_readers.sh
source "$src/npm_readers.sh"
command -v sqlite3 >/dev/null || skip "the sqlite3 shell is not installed (deploy/install-deps.sh)"
install_readers "$src" "$npm_dir"

work=$(mktemp -d "$bin/export.XXXXXX")
trap 'rm -rf "$work"' EXIT
db=$work/r.db
episode_flags=(--world office --seed 3 --max-steps 8 --snapshot-every 2)
"$vorex" sim "${episode_flags[@]}" --db "$db" >/dev/null                 # run 1
"$vorex" sim "${episode_flags[@]}" --record-scans --db "$db" >/dev/null  # run 2
# run 3: voronoi decides in geodesic cells (/<robot>/cell_grid)
"$vorex" sim "${episode_flags[@]}" --strategy voronoi --db "$db" >/dev/null

# One query's rows as a JSON array ("[]" for none: the shell prints nothing then).
rows() {
  local out
  out=$(sqlite3 -readonly -json "$db" "$1")
  echo "${out:-[]}"
}

status=0
for run in 1 2 3; do
  e=$(sqlite3 -readonly "$db" "SELECT id FROM episodes WHERE run_id = $run AND episode_index = 0")
  mcap=$work/run$run.mcap
  "$vorex" export "$run" --db "$db" --mcap "$mcap"
  {
    echo '{"run":'
    rows "SELECT strategy FROM runs WHERE id = $run"
    echo ',"episode":'
    rows "SELECT steps, time_s, coverage, overlap FROM episodes WHERE id = $e"
    echo ',"robots":'
    rows "SELECT name FROM robots WHERE episode_id = $e ORDER BY robot_index"
    echo ',"poses":'
    rows "SELECT r.name, p.stamp_s, p.x, p.y, p.yaw FROM poses p JOIN robots r ON r.id = p.robot_id
          WHERE p.episode_id = $e ORDER BY r.robot_index, p.stamp_s"
    echo ',"decisions":'
    rows "SELECT r.name, d.stamp_s, d.pose_x, d.pose_y, d.target_x, d.target_y, d.cell, d.cell_kind
          FROM decisions d JOIN robots r ON r.id = d.robot_id WHERE d.episode_id = $e ORDER BY d.id"
    echo ',"metrics":'
    rows "SELECT step, stamp_s, coverage FROM step_metrics WHERE episode_id = $e ORDER BY step"
    echo ',"snapshots":'
    rows "SELECT step, resolution, origin_x, origin_y, width, height,
                 hex(sqlar_uncompress(data, width * height)) AS cells
          FROM map_snapshots WHERE episode_id = $e ORDER BY step"
    echo ',"scans":'
    rows "SELECT r.name, s.stamp_s, s.pose_x, s.pose_y, s.pose_yaw, s.angle_min, s.angle_increment,
                 s.range_min, s.range_max, s.beams, hex(s.ranges) AS ranges
          FROM scans s JOIN robots r ON r.id = s.robot_id WHERE s.episode_id = $e
          ORDER BY r.robot_index, s.stamp_s"
    echo '}'
  } >"$work/run$run.json"
  echo "export_interop: run $run: $(stat -c %s "$mcap") bytes"
  node "$npm_dir/check_export.mjs" "$mcap" "$work/run$run.json" || status=1
done

# Bad input is one clear error, exit 2, and no file.
if "$vorex" export 9 --db "$db" --mcap "$work/none.mcap" 2>"$work/err"; then
  echo "export_interop: FAIL: exporting a missing run succeeded" >&2
  status=1
fi
grep -q "no run 9" "$work/err" || { echo "export_interop: FAIL: $(cat "$work/err")" >&2; status=1; }
[[ ! -e $work/none.mcap ]] || { echo "export_interop: FAIL: a file for a missing run" >&2; status=1; }
exit $status
