#!/usr/bin/env bash
# Builds holo's libFuzzer targets (clang 14, ASan + UBSan; fuzz/fuzz.cmake) in build/fuzz and runs
# each for SECONDS (default 60), as many at a time as there are cores, from its seed corpus
# (fuzz/corpus/TARGET). A crash, a leak, an input running past 10 s or over 2 GiB fails the run;
# the input is left in build/fuzz/runs/TARGET/.
# Usage: scripts/fuzz.sh [SECONDS] [TARGET...]   (targets: the folders of fuzz/corpus)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
shift || true
scripts/install-deps.sh --test
start=$(date +%s)
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz
echo "fuzz: built in $(( $(date +%s) - start )) s"

targets=("$@")
if [[ ${#targets[@]} -eq 0 ]]; then
  for dir in fuzz/corpus/*/; do targets+=("$(basename "$dir")"); done
fi
# The targets' input files, in memory where there is /dev/shm; removed at the end.
HOLO_FUZZ_TMPDIR=$(mktemp -d /dev/shm/holo-fuzz-run.XXXXXX 2>/dev/null || mktemp -d)
export HOLO_FUZZ_TMPDIR
trap 'rm -rf "$HOLO_FUZZ_TMPDIR"' EXIT
export ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1
export LSAN_OPTIONS="suppressions=$PWD/cmake/lsan.supp"
# One target: its log, summary line and status go to build/fuzz/runs/TARGET/.
RunTarget() {
  local target=$1 work=build/fuzz/runs/$1
  rm -rf "$work" && mkdir -p "$work/corpus"
  # The run adds what it finds to a copy: the seeds in the repository stay as they are.
  cp fuzz/corpus/"$target"/* "$work/corpus/"
  local status=ok
  build/fuzz/fuzz_"$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
    -print_final_stats=1 -artifact_prefix="$work/" "$work/corpus" >"$work/log" 2>&1 || status=FAILED
  # "#123 DONE cov: 456 ft: 789 ..." and "stat::average_exec_per_sec: N"
  local done_line rate
  done_line=$(grep -E '^#[0-9]+[[:space:]]+DONE' "$work/log" | tail -1 || true)
  rate=$(grep -oE 'average_exec_per_sec:[[:space:]]+[0-9]+' "$work/log" | grep -oE '[0-9]+$' || echo "?")
  printf 'fuzz: %-14s %-6s %s exec/s  %s\n' "$target" "$status" "$rate" "$done_line" >"$work/summary"
  echo "$status" >"$work/status"
}

# As many targets at a time as there are cores.
jobs=$(nproc)
for target in "${targets[@]}"; do
  while [[ $(jobs -rp | wc -l) -ge $jobs ]]; do wait -n || true; done
  RunTarget "$target" &
done
wait
failed=()
for target in "${targets[@]}"; do
  cat "build/fuzz/runs/$target/summary"
  if [[ $(cat "build/fuzz/runs/$target/status") != ok ]]; then
    failed+=("$target")
    tail -40 "build/fuzz/runs/$target/log"
  fi
done
if [[ ${#failed[@]} -gt 0 ]]; then
  echo "fuzz: failed: ${failed[*]} (inputs and logs in build/fuzz/runs/)" >&2
  exit 1
fi
echo "fuzz: ${#targets[@]} targets, ${seconds} s each, ${jobs} at a time, finished in $(( $(date +%s) - start )) s"
