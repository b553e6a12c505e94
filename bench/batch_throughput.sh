#!/usr/bin/env bash
# holo batch throughput (docs/batch.md "Throughput"): items per second of a serial run with two
# threads against mpirun -np 2 with one thread per rank, on a job of 8 items of 1e4 points at
# 480 x 270 (medians of 3 runs each), and the batch machinery's share of an item's time at
# 1920 x 1080 (hashing and the manifest, from the manifest's timings). Prints a table and JSON.
# Usage: bench/batch_throughput.sh [BUILD_DIR]   (default build/release)
set -euo pipefail
cd "$(dirname "$0")/.."
holo="${1:-build/release}/holo"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1

cat >"$work/job.toml" <<'TOML'
[slm]
width = 480
height = 270
[render]
points = 10000
frames = 1
[[batch.scenes]]
demo = true
[batch.scenes.orbit]
center = [0.0, -0.3, -3.0]
radius = 3.0
start = -8.0
end = 8.0
count = 8
TOML
sed -e 's/width = 480/width = 1920/' -e 's/height = 270/height = 1080/' -e 's/count = 8/count = 3/' \
  "$work/job.toml" >"$work/full.toml"

# Seconds of one run into a fresh folder.
TimeRun() {
  rm -rf "$work/out"
  local start end
  start=$(date +%s.%N)
  "$@" >/dev/null 2>&1
  end=$(date +%s.%N)
  echo "$end - $start" | bc -l
}
Median() { printf '%s\n' "$@" | sort -g | sed -n 2p; }

# Warm-up: FFTW plans and the page cache.
"$holo" batch "$work/job.toml" --out "$work/warm" --threads 2 >/dev/null 2>&1
serial=() mpi=()
for run in 1 2 3; do
  serial+=("$(TimeRun "$holo" batch "$work/job.toml" --out "$work/out" --threads 2)")
  if command -v mpirun >/dev/null; then
    mpi+=("$(TimeRun mpirun --oversubscribe --bind-to core -np 2 "$holo" batch "$work/job.toml" --out "$work/out" --threads 1)")
  fi
done
serialSeconds=$(Median "${serial[@]}")
serialRate=$(echo "8 / $serialSeconds" | bc -l)
mpiRate=0 ratio=0 mpiSeconds=0
if [[ ${#mpi[@]} -gt 0 ]]; then
  mpiSeconds=$(Median "${mpi[@]}")
  mpiRate=$(echo "8 / $mpiSeconds" | bc -l)
  ratio=$(echo "$mpiRate / $serialRate" | bc -l)
fi

# Overhead at 1920 x 1080: hashing and manifest against the item's whole time.
rm -rf "$work/full-out"
"$holo" batch "$work/full.toml" --out "$work/full-out" --threads 2 >/dev/null 2>&1
overhead=$(python3 - "$work/full-out/manifest.json" <<'PY'
import json, statistics, sys
items = json.load(open(sys.argv[1]))["items"]
shares = [i["timings"]["hash_ms"] / i["timings"]["total_ms"] for i in items]
totals = [i["timings"]["total_ms"] for i in items]
hashes = [i["timings"]["hash_ms"] for i in items]
print(f"{statistics.median(shares):.4f} {statistics.median(totals):.0f} {statistics.median(hashes):.1f}")
PY
)
read -r share itemMs hashMs <<<"$overhead"

printf '%-52s %s\n' "serial, 2 threads: items/s (median of 3)" "$(printf '%.3f' "$serialRate") (${serial[*]} s)"
printf '%-52s %s\n' "mpirun -np 2, 1 thread a rank: items/s (median of 3)" "$(printf '%.3f' "$mpiRate") (${mpi[*]:-none} s)"
printf '%-52s %s\n' "MPI / serial" "$(printf '%.3f' "$ratio")"
printf '%-52s %s\n' "1920 x 1080 item: total ms, hash ms, share (median)" "$itemMs $hashMs $share"
printf '{"serial_items_per_s": %.4f, "mpi2_items_per_s": %.4f, "ratio": %.4f, "full_item_ms": %s, "full_hash_ms": %s, "overhead_share": %s}\n' \
  "$serialRate" "$mpiRate" "$ratio" "$itemMs" "$hashMs" "$share"
