#!/usr/bin/env bash
# The live view's interoperability test (ctest: ws_interop, label interop): a real vorexd with
# --ws-listen 127.0.0.1:0, a real `vorex fleet` against it, and Foxglove's own WebSocket client
# (@foxglove/ws-protocol over the `ws` package) watching: check_live.mjs subscribes to /map,
# /vorex/metrics and the robots' poses and goals, decodes them against the advertised schemas
# and checks their values. The fleet's result must equal `vorex sim`'s for the same episode (a
# viewer changes no decision). A --ws-listen beyond loopback without a token must be refused.
#
#   run_ws_interop.sh VOREXD VOREX SOURCE_DIR BINARY_DIR
#
# The ports are learned from vorexd's stdout ("listening tcp://..." then "listening ws://...").
# The npm packages install with `npm ci` from SOURCE_DIR's package-lock.json into BINARY_DIR/npm,
# once per lock file. When node or npm is missing, or the install fails (no registry), the test
# is skipped (exit 77) unless VOREX_REQUIRE_INTEROP is set, when it fails.
set -euo pipefail

vorexd=$1
vorex=$2
src=$3
bin=$4
npm_dir=$bin/npm

test_name=ws_interop
# shellcheck source=../interop/npm_readers.sh
source "$src/../interop/npm_readers.sh"
install_readers "$src" "$npm_dir"

work=$(mktemp -d "$bin/run.XXXXXX")
daemon_pid=
client_pid=
cleanup() {
  [[ -n $client_pid ]] && kill "$client_pid" 2>/dev/null || true
  [[ -n $daemon_pid ]] && kill -KILL "$daemon_pid" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT

fail() {
  echo "ws_interop: FAILED: $1" >&2
  echo "--- vorexd log (last 30 lines):" >&2
  tail -30 "$work/vorexd.log" >&2 || true
  exit 1
}

# Beyond loopback without a token: refused at start (exit 2), before anything is created.
refused=0
"$vorexd" --listen 127.0.0.1:0 --ws-listen 0.0.0.0:0 --no-dds --db "$work/refused.db" \
  >/dev/null 2>"$work/refused.log" || refused=$?
[[ $refused -eq 2 ]] || fail "--ws-listen 0.0.0.0:0 without a token: exit $refused, expected 2"
grep -q "not a loopback address" "$work/refused.log" || fail "the refusal does not say why"
[[ ! -e $work/refused.db ]] || fail "the refused daemon created its database"

strategy=nearest
episode=(--world office --robots 2 --seed 3 --schedule sync)

"$vorexd" --listen 127.0.0.1:0 --ws-listen 127.0.0.1:0 --no-dds --db "$work/vorex.db" \
  --strategy "$strategy" >"$work/vorexd.out" 2>"$work/vorexd.log" &
daemon_pid=$!
for _ in $(seq 600); do
  [[ $(wc -l <"$work/vorexd.out") -ge 2 ]] && break
  kill -0 "$daemon_pid" 2>/dev/null || fail "vorexd exited at start"
  sleep 0.1
done
tcp=$(grep -m1 -o 'tcp://127.0.0.1:[0-9]*' "$work/vorexd.out") || fail "no tcp:// line"
ws=$(grep -m1 -o 'ws://127.0.0.1:[0-9]*' "$work/vorexd.out") || fail "no ws:// line"
echo "ws_interop: vorexd at $tcp, live view at $ws"

node "$npm_dir/check_live.mjs" "$ws" 2 "$work/ready" "$work/fleet.json" &
client_pid=$!
for _ in $(seq 300); do
  [[ -e $work/ready ]] && break
  kill -0 "$client_pid" 2>/dev/null || fail "the client exited before it was ready"
  sleep 0.1
done
[[ -e $work/ready ]] || fail "the client did not subscribe within 30 s"

"$vorex" fleet --server "$tcp" "${episode[@]}" --json >"$work/fleet.part" ||
  fail "vorex fleet failed"
mv "$work/fleet.part" "$work/fleet.json"
status=0
wait "$client_pid" || status=1
client_pid=

kill -TERM "$daemon_pid"
daemon_status=0
wait "$daemon_pid" || daemon_status=$?
daemon_pid=
[[ $daemon_status -eq 0 ]] || fail "vorexd exited with $daemon_status after SIGTERM"

# A viewer changes no decision: the episode over the wire, watched, is the in-process one.
"$vorex" sim --strategy "$strategy" "${episode[@]}" --json >"$work/sim.json" || fail "vorex sim failed"
node -e '
  const fs = require("fs");
  const strip = (f) => { const j = JSON.parse(fs.readFileSync(f, "utf8").trim().split("\n").pop());
                         delete j.wall_s; delete j.server; return j; };
  const a = strip(process.argv[1]), b = strip(process.argv[2]);
  const keys = [...new Set([...Object.keys(a), ...Object.keys(b)])].filter((k) =>
    JSON.stringify(a[k]) !== JSON.stringify(b[k]));
  if (keys.length > 0) { console.error("ws_interop: FAILED: fleet and sim differ in " + keys.join(", ")); process.exit(1); }
  console.log("ws_interop: the watched fleet equals vorex sim (" + Object.keys(a).length + " fields)");
' "$work/fleet.json" "$work/sim.json" || status=1
exit $status
