#!/bin/bash
# `make demo`: the service as a user runs it. Starts vorexd on loopback (a free port, the
# embedded SQLite file under build/demo/), runs a 2-robot simulated fleet on the hall world
# against it over TCP, stops the daemon with SIGTERM, and prints the run from the database.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-build/release}
VOREXD=$BIN/server/vorexd
VOREX=$BIN/cli/vorex
STRATEGY=${STRATEGY:-}
if [[ -z "$STRATEGY" ]]; then
  # The strategy that does best in the README's tables ("The learned policies"), so that a
  # newcomer watches the demo reach the target coverage: vrptr, the shipped learned policy.
  STRATEGY=vrptr
fi
DIR=build/demo
rm -rf "$DIR" && mkdir -p "$DIR"
"$VOREXD" --listen 127.0.0.1:0 --db "$DIR/vorex.db" --strategy "$STRATEGY" --no-dds \
  >"$DIR/vorexd.out" 2>"$DIR/vorexd.log" &
PID=$!
trap 'kill $PID 2>/dev/null || true' EXIT
for _ in $(seq 1 100); do
  grep -q '^listening ' "$DIR/vorexd.out" 2>/dev/null && break
  sleep 0.1
done
URL=$(sed -n 's/^listening //p' "$DIR/vorexd.out")
[[ -n "$URL" ]] || { echo "vorexd did not start:"; cat "$DIR/vorexd.log"; exit 1; }
echo "vorexd ($STRATEGY) is listening on $URL; log in $DIR/vorexd.log"
"$VOREX" fleet --server "$URL" --world hall --robots 2 --seed 7 --png "$DIR/demo-hall.png"
kill -TERM $PID
wait $PID
trap - EXIT
echo
echo "stored in $DIR/vorex.db:"
"$VOREX" runs show 1 --db "$DIR/vorex.db"
echo "picture of the run: $DIR/demo-hall.png"
