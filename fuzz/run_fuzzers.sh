#!/usr/bin/env bash
# Runs the libFuzzer targets of fuzz/ (built by the `fuzz` preset) for a set time each and
# prints, per target, executions, executions per second, coverage (libFuzzer's "cov:" edges and
# "ft:" features), the corpus size and the crashes found.
#
#   fuzz/run_fuzzers.sh [--campaign] SECONDS [TARGET...]
#
# Default (what `make test` runs): each target starts from its seed corpus (fuzz/corpus/<t>/)
# in a fresh folder and stops at the first crash; the script exits 1 if any target crashed.
# --campaign (what `make fuzz` runs): the corpus grows in build/fuzz/corpus/<t>/ across runs,
# libFuzzer's fork mode keeps fuzzing past a crash (the figure counts every crash of the run,
# the same bug found again included) and the known reproducers (fuzz/corpus/<t>/crash-*) are
# left out of the seeds; the script still exits 1 if there was a crash. Crash inputs land in build/fuzz/artifacts/;
# reproduce one with `build/fuzz/fuzz/<t> build/fuzz/artifacts/<t>-crash-...`.
# Environment: FUZZ_JOBS (targets run at once, default 2), FUZZ_NICE (nice level, default 0).
set -euo pipefail

campaign=0
if [[ ${1:-} == --campaign ]]; then
  campaign=1
  shift
fi
if [[ $# -lt 1 || ! $1 =~ ^[0-9]+$ || $1 -lt 1 ]]; then
  echo "usage: fuzz/run_fuzzers.sh [--campaign] SECONDS [TARGET...]" >&2
  exit 2
fi
seconds=$1
shift
targets=("$@")
((${#targets[@]})) || targets=(framing_fuzzer convert_fuzzer map_load_fuzzer dds_convert_fuzzer)

root=$(cd "$(dirname "$0")/.." && pwd)
bin=$root/build/fuzz/fuzz
out=$root/build/fuzz
jobs=${FUZZ_JOBS:-2}
niceness=${FUZZ_NICE:-0}
mkdir -p "$out/logs" "$out/artifacts"
for t in "${targets[@]}"; do
  if [[ ! -x $bin/$t ]]; then
    echo "run_fuzzers: $bin/$t is not built (cmake --build --preset fuzz)" >&2
    exit 2
  fi
  if [[ ! -d $root/fuzz/corpus/$t ]]; then
    echo "run_fuzzers: no seed corpus fuzz/corpus/$t" >&2
    exit 2
  fi
done

# One target: its log in build/fuzz/logs/<t>.log, its exit status in <t>.rc.
run_one() {
  local t=$1 corpus
  rm -f "$out/artifacts/$t-"*
  if ((campaign)); then
    corpus=$out/corpus/$t
  else
    corpus=$out/smoke-corpus/$t
    rm -rf "$corpus"
  fi
  mkdir -p "$corpus"
  local flags=(-max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1
    -artifact_prefix="$out/artifacts/$t-")
  ((campaign)) && flags+=(-fork=1 -ignore_crashes=1 -ignore_ooms=1 -ignore_timeouts=1)
  # The seeds; in a campaign without the known crash reproducers (crash-*), which would only
  # be found again and again.
  local seeds=$root/fuzz/corpus/$t
  if ((campaign)); then
    seeds=$out/seeds/$t
    rm -rf "$seeds"
    mkdir -p "$seeds"
    find "$root/fuzz/corpus/$t" -maxdepth 1 -type f ! -name 'crash-*' -exec cp {} "$seeds/" \;
  fi
  # The CPU time of the target and every process it forked [s], beside the wall-clock time:
  # on a loaded machine executions per CPU second say more than executions per second.
  local rc=0 TIMEFORMAT='%U %S'
  { time nice -n "$niceness" "$bin/$t" "${flags[@]}" "$corpus" "$seeds" \
    >"$out/logs/$t.log" 2>&1 || rc=$?; } 2>"$out/logs/$t.cpu"
  echo "$rc" >"$out/logs/$t.rc"
}

start=$(date +%s)
for t in "${targets[@]}"; do
  rm -f "$out/logs/$t.rc"
  run_one "$t" &
  while (($(jobs -rp | wc -l) >= jobs)); do wait -n || true; done
done
wait

# The figures, from libFuzzer's last status line and final statistics.
failed=0
printf '%-20s %8s %8s %12s %9s %9s %7s %7s %8s %8s\n' target seconds "cpu s" executions exec/s \
  "exec/cpu" cov ft corpus crashes
for t in "${targets[@]}"; do
  log=$out/logs/$t.log
  rc=$(cat "$out/logs/$t.rc")
  last=$(grep -E '^#[0-9]+.*cov: ' "$log" | tail -n 1 || true)
  cov=$(sed -nE 's/.* cov: ([0-9]+).*/\1/p' <<<"$last")
  ft=$(sed -nE 's/.* ft: ([0-9]+).*/\1/p' <<<"$last")
  corpus=$(sed -nE 's/.* corp: ([0-9]+).*/\1/p' <<<"$last")
  if ((campaign)); then
    # Fork mode: "#<execs>: cov: .. ft: .. corp: .. exec/s <of the last job> ..."; the rate
    # here is over the whole run, the crashes are the inputs saved (crash-, oom-, timeout-).
    execs=$(sed -nE 's/^#([0-9]+):.*/\1/p' <<<"$last")
    rate=$((${execs:-0} / seconds))
    crashes=$(find "$out/artifacts" -maxdepth 1 -name "$t-*" | wc -l)
  else
    execs=$(sed -nE 's/^stat::number_of_executed_units: ([0-9]+)/\1/p' "$log")
    rate=$(sed -nE 's/^stat::average_exec_per_sec: +([0-9]+)/\1/p' "$log")
    crashes=$((rc == 0 ? 0 : 1))
  fi
  cpu=$(awk '{ printf "%.0f", $1 + $2 }' "$out/logs/$t.cpu" 2>/dev/null || true)
  per_cpu=?
  [[ -n ${execs:-} && ${cpu:-0} -gt 0 ]] && per_cpu=$((execs / cpu))
  printf '%-20s %8s %8s %12s %9s %9s %7s %7s %8s %8s\n' "$t" "$seconds" "${cpu:-?}" \
    "${execs:-?}" "${rate:-?}" "$per_cpu" "${cov:-?}" "${ft:-?}" "${corpus:-?}" "$crashes"
  if ((crashes > 0 || (!campaign && rc != 0))); then
    failed=1
    saved=$(find "$out/artifacts" -maxdepth 1 -name "$t-*" | sort)
    echo "  $t: crash; log $log; $(grep -c . <<<"$saved") inputs saved, e.g. $(head -n 1 <<<"$saved")" >&2
    # Each distinct place that failed, with how often.
    grep -E 'runtime error|contract broken|ERROR: (AddressSanitizer|libFuzzer)' "$log" |
      sed -E 's/^==[0-9]+==//; s/: runtime error: ([a-z -]+).*/: \1/; s/ \(.*$//' |
      sort | uniq -c | sort -rn | head -n 8 | sed 's/^/  /' >&2 || true
  fi
done
echo "fuzz: ${#targets[@]} targets, ${seconds} s each, $(($(date +%s) - start)) s wall"
exit "$failed"
