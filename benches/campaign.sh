#!/usr/bin/env bash
# The speed campaign of docs/performance.md in one command: the machine, event-driven MD
# against the fastest public code in paired rounds, ESMC against its roofline, and the
# scaling of replicas.
#
#   REFERENCE_EDMD=/path/to/EDMD bash benches/campaign.sh [ROUNDS]
#
# REFERENCE_EDMD is a checkout of github.com/FSmallenburg/EDMD (see benches/reference_edmd.sh);
# without it the MD table is skipped. NATIVE=1 also runs the MD table with this crate built
# for the machine's own CPU (RUSTFLAGS="-C target-cpu=native", in target/native), as the
# reference is (gcc -march=native). PRESSURE=MB runs the MD table beside a co-runner that
# streams over MB megabytes (the memory_latency bench's --stream mode): what a busy
# neighbour on the shared L3 does to both codes. With valgrind installed it also counts the MD
# instructions and simulated cache misses per collision of both codes
# (benches/edmd_counts.sh), which no load disturbs. The tables are markdown, on standard
# output.
set -euo pipefail
ROUNDS=${1:-5}
HERE=$(cd "$(dirname "$0")/.." && pwd)
cd "$HERE"
TARGET=${CARGO_TARGET_DIR:-$HERE/target}

echo "## Machine"
echo
lscpu | grep -E "^(Model name|Core\(s\) per socket|L1d|L2|L3)" | sed 's/^/    /'
for level in 2 3; do
  f=/sys/devices/system/cpu/cpu0/cache/index$level/size
  [ -r "$f" ] && echo "    L$level of cpu0 (sysfs): $(cat "$f")"
done
echo "    load average: $(cut -d' ' -f1-3 /proc/loadavg)"
echo

PRESSURE_PID=
# The streamer is cargo's child: stop it, then cargo.
stop_pressure() {
  if [ -n "$PRESSURE_PID" ]; then
    pkill -P "$PRESSURE_PID" 2>/dev/null || true
    kill "$PRESSURE_PID" 2>/dev/null || true
  fi
}
trap stop_pressure EXIT
if [ -n "${PRESSURE:-}" ]; then
  cargo bench --bench memory_latency --no-run 2>&1 | tail -1 >&2
  cargo bench --bench memory_latency -- --stream "$PRESSURE" > /dev/null 2>&1 &
  PRESSURE_PID=$!
  sleep 2
  echo "(beside a co-runner streaming over $PRESSURE MB)"
  echo
fi

if [ -n "${REFERENCE_EDMD:-}" ]; then
  echo "## Event-driven MD against the reference (paired rounds, collisions per CPU-second)"
  echo
  echo "This crate built for generic x86-64:"
  bash benches/reference_edmd.sh "$ROUNDS" | sed -n '/^| N /,$p'
  if [ "${NATIVE:-0}" = 1 ]; then
    echo
    echo "This crate built with -C target-cpu=native (the reference: gcc -march=native):"
    RUSTFLAGS="-C target-cpu=native" CARGO_TARGET_DIR="$TARGET/native" \
      bash benches/reference_edmd.sh "$ROUNDS" | sed -n '/^| N /,$p'
  fi
  echo
else
  echo "(REFERENCE_EDMD is not set: the MD table against the reference is skipped.)"
  echo
fi

if command -v valgrind > /dev/null; then
  echo "## Event-driven MD: instructions and simulated cache misses per collision"
  echo
  bash benches/edmd_counts.sh | grep -v '^N = '
  echo
else
  echo "(valgrind is not installed: the MD instruction counts are skipped.)"
  echo
fi

stop_pressure
PRESSURE_PID=
[ -n "${PRESSURE:-}" ] && exit 0

echo "## ESMC against its roofline"
echo
LATENCY=$(MEMORY_LATENCY_ROUNDS=${MEMORY_LATENCY_ROUNDS:-5} cargo bench --bench memory_latency 2>/dev/null)
echo "$LATENCY" | grep -vE '^(Running|Finished|Compiling)'
GHZ=$(echo "$LATENCY" | grep -o 'the clock: [0-9.]* GHz' | awk '{print $3}' | head -1)
cargo build --release --example esmc_throughput 2>&1 | tail -1 >&2
echo
echo "| state | N | accepted collisions per CPU-second (median of $ROUNDS) | ns per collision |"
echo "|---|---|---|---|"
for state in 2d 3d; do
  for n in 10000 100000; do
    rates=$(for r in $(seq "$ROUNDS"); do
      "$TARGET/release/examples/esmc_throughput" "$state" "$n" 5000000 |
        grep -o '[0-9.e+]* collisions per CPU' | awk '{print $1}'
    done | sort -g)
    median=$(echo "$rates" | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}')
    echo "| $state | $n | $median | $(awk -v r="$median" 'BEGIN {printf "%.0f", 1e9 / r}') |"
  done
done
echo
echo "The bound from the counts of docs/performance.md (\"ESMC against its limit\"): 974"
echo "instructions per accepted collision at 4 per cycle, at the clock of the integer chain"
echo "above (${GHZ:-?} GHz): $(awk -v g="${GHZ:-0}" 'BEGIN { if (g > 0) printf "%.0f ns, %.2e collisions per second", 974 / 4 / g, 4 * g * 1e9 / 974; else print "no clock measured" }')."
echo "The other limits there (memory with the loads overlapped, the generator's chain, the"
echo "floating point) are lower."
echo

echo "## Replicas: one thread against two"
echo
ROUNDS=$ROUNDS cargo bench --bench replicas 2>/dev/null | grep '^|'
