#!/usr/bin/env bash
# Instructions and simulated cache misses per collision of this crate's event-driven MD and,
# when REFERENCE_EDMD is set, of the reference code (see benches/reference_edmd.sh), for
# elastic spheres at one N and φ. Valgrind counts every instruction, so these figures are
# exact and do not depend on the host's load; the caches are simulated with the sizes of
# the host's L1d and L2 (the last level valgrind models), or those given.
#
#   [REFERENCE_EDMD=/path/to/EDMD] bash benches/edmd_counts.sh [N] [PHI]
#
# Defaults: N = 10976, φ = 0.4, L1D=32768 and L2=524288 bytes, 8-way, 64-byte lines.
# This crate: `edmd_rate N PHI METHOD 1 B` for B = 50 000 and 250 000 collisions, and the
# difference divided by 200 000, for METHOD = cells and lists of skin 0.5 (SKINS sets
# others). The reference: its fastest variant at φ ≥ 0.3 (Single/) run to t = 2 and to
# t = 10⁻⁶, and the difference divided by the difference in collisions. Each valgrind run
# takes about a minute at N = 10 976.
set -euo pipefail
N=${1:-10976}
PHI=${2:-0.4}
L1D=${L1D:-32768}
L2=${L2:-524288}
SKINS=${SKINS:-cells 0.5}
HERE=$(cd "$(dirname "$0")/.." && pwd)
command -v valgrind > /dev/null || { echo "this script needs valgrind" >&2; exit 1; }
SIM="--cache-sim=yes --D1=$L1D,8,64 --LL=$L2,8,64"

# "instructions L1d_misses L2_misses" of one command, from cachegrind's summary.
counts() {
  local log
  log=$(mktemp)
  valgrind --tool=cachegrind $SIM --cachegrind-out-file=/dev/null "$@" > "$log" 2>&1
  awk '/I *refs:/ { gsub(",", "", $4); i = $4 }
       /D1 *misses:/ { gsub(",", "", $4); d = $4 }
       /LLd misses:/ { gsub(",", "", $4); l = $4 }
       END { print i, d, l }' "$log"
  rm -f "$log"
}

(cd "$HERE" && cargo build --release --example edmd_rate 2>&1 | tail -1 >&2)
OURS="${CARGO_TARGET_DIR:-$HERE/target}/release/examples/edmd_rate"

echo "N = $N, phi = $PHI; simulated L1d $L1D B and L2 $L2 B, 8-way, 64-byte lines"
echo
echo "| code | instructions per collision | L1d misses | L2 misses |"
echo "|---|---|---|---|"
if [ -n "${REFERENCE_EDMD:-}" ]; then
  REF=$REFERENCE_EDMD
  WORK=${WORK:-/tmp/reference-edmd}
  CFLAGS="-Wall -Ofast -funroll-loops -march=native"
  source "$HERE/benches/reference_build.sh"
  rows=()
  for maxtime in 2 1e-6; do
    binary=$(build_reference Single "$N" "$PHI" "$maxtime")
    dir="$binary.count"
    rm -rf "$dir" && mkdir -p "$dir"
    c=$(cd "$dir" && counts "$binary")
    collisions=$(cd "$dir" && "$binary" | grep -o 'Collisions: [0-9]*' | tail -1 | awk '{print $2}')
    rows+=("$c ${collisions:-0}")
  done
  echo "${rows[0]} ${rows[1]}" | awk '{ c = $4 - $8; printf "| reference, Single/ | %.0f | %.1f | %.1f |\n", ($1 - $5) / c, ($2 - $6) / c, ($3 - $7) / c }'
fi
for skin in $SKINS; do
  small=$(counts "$OURS" "$N" "$PHI" "$skin" 1 50000)
  large=$(counts "$OURS" "$N" "$PHI" "$skin" 1 250000)
  label="this crate, cells"
  [ "$skin" != cells ] && label="this crate, lists of skin $skin"
  echo "$small $large" | awk -v label="$label" '{ c = 200000; printf "| %s | %.0f | %.1f | %.1f |\n", label, ($4 - $1) / c, ($5 - $2) / c, ($6 - $3) / c }'
done
