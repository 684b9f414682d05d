#!/usr/bin/env bash
# Side-by-side speed of this crate's event-driven MD and the public reference code of
# Smallenburg (F. Smallenburg, "Efficient event-driven simulations of hard spheres",
# Eur. Phys. J. E 45, 22 (2022); https://github.com/FSmallenburg/EDMD) for elastic hard
# spheres on the same machine, in paired rounds.
#
#   REFERENCE_EDMD=/path/to/EDMD bash benches/reference_edmd.sh [ROUNDS]
#
# ONLY="10976 0.4" runs one case. REFERENCE_EDMD is a checkout of that repository (its Single/ and Cell/ folders; Single/
# has no copy of mt19937ar.c, which is taken from Grow/). The reference code is not part of
# this crate and is never copied into it: this script writes configured copies of its
# sources under $WORK (default /tmp/reference-edmd) and builds them with the flags of its
# Makefiles.
#
# Each case is one (N, phi) with the reference variant that is fastest there (Cell/ at
# phi = 0.2, Single/ with neighbour lists at phi = 0.4; both are run by
# `VARIANTS=both`). N = 4 k^3 for the reference's FCC start: 10976 and 108000. A round
# runs the reference once and `edmd_rate` once, in alternating order, and takes:
#   - reference: collisions per CPU-second of a run to MAXTIME from its FCC start,
#     minus a run of the same build to t = 1e-6 (set-up: lattice, lists, first events);
#   - this crate: collisions per CPU-second of the thread over one batch of about as
#     many collisions, after 5 collisions per particle of relaxation.
# It prints every round, then per case the medians, the median of the per-round ratios,
# the rounds won and the one-sided sign-test p-value of "this crate is not faster".
set -euo pipefail
ROUNDS=${1:-7}
REF=${REFERENCE_EDMD:?set REFERENCE_EDMD to a checkout of github.com/FSmallenburg/EDMD}
WORK=${WORK:-/tmp/reference-edmd}
VARIANTS=${VARIANTS:-best}
CFLAGS="-Wall -Ofast -funroll-loops -march=native"
HERE=$(cd "$(dirname "$0")/.." && pwd)
for tool in gcc /usr/bin/time; do
  command -v "$tool" > /dev/null || { echo "this script needs $tool (GNU time for /usr/bin/time)" >&2; exit 1; }
done
for file in Single/mdSingle.c Single/mdSingle.h Cell/mdCell.c Cell/mdCell.h Grow/mt19937ar.c; do
  [ -f "$REF/$file" ] || { echo "$REF/$file is missing: REFERENCE_EDMD must be a checkout of FSmallenburg/EDMD" >&2; exit 1; }
done
mkdir -p "$WORK"

# Cases: N, phi, fastest reference variant, reference MAXTIME, collisions of our batch.
CASES=(
  "10976 0.2 Cell 60 1500000"
  "10976 0.4 Single 20 2000000"
  "108000 0.2 Cell 6 1500000"
  "108000 0.4 Single 2 2000000"
)

# build_reference VARIANT N PHI MAXTIME: configured copy of the reference, compiled.
source "$HERE/benches/reference_build.sh"

# "collisions cpu_seconds" of one run of a reference binary, in its own folder.
run_reference() {
  local binary=$1 dir="$1.run"
  rm -rf "$dir" && mkdir -p "$dir"
  (cd "$dir" && /usr/bin/time -f "%U %S" -o cpu.txt "$binary" > log.txt 2>&1)
  local collisions
  collisions=$(grep -o 'Collisions: [0-9]*' "$dir/log.txt" | tail -1 | awk '{print $2}')
  echo "${collisions:-0} $(awk '{print $1 + $2}' "$dir/cpu.txt")"
}

reference_rate() {
  local variant=$1 n=$2 phi=$3 maxtime=$4
  local full setup
  full=$(run_reference "$(build_reference "$variant" "$n" "$phi" "$maxtime")")
  setup=$(run_reference "$(build_reference "$variant" "$n" "$phi" 1e-6)")
  echo "$full $setup" | awk '{ printf "%.4g\n", ($1 - $3) / ($2 - $4) }'
}

(cd "$HERE" && cargo build --release --example edmd_rate 2>&1 | tail -1)
OURS="${CARGO_TARGET_DIR:-$HERE/target}/release/examples/edmd_rate"
ours_rate() {
  "$OURS" "$1" "$2" default 1 "$3" | sed -E 's/.*per CPU-second ([0-9.e+]+);.*/\1/'
}

RESULTS=$(mktemp)
for case in "${CASES[@]}"; do
  read -r n phi best maxtime batch <<< "$case"
  # ONLY="N PHI" runs one case.
  if [ -n "${ONLY:-}" ] && [ "$ONLY" != "$n $phi" ]; then continue; fi
  variants=$best
  [ "$VARIANTS" = both ] && variants="Single Cell"
  for variant in $variants; do
    for round in $(seq "$ROUNDS"); do
      if [ $((round % 2)) = 1 ]; then
        ref=$(reference_rate "$variant" "$n" "$phi" "$maxtime"); ours=$(ours_rate "$n" "$phi" "$batch")
      else
        ours=$(ours_rate "$n" "$phi" "$batch"); ref=$(reference_rate "$variant" "$n" "$phi" "$maxtime")
      fi
      echo "N=$n phi=$phi reference=$variant round $round: reference $ref, this crate $ours" \
        "(load $(cut -d' ' -f1 /proc/loadavg))"
      echo "$n $phi $variant $ref $ours" >> "$RESULTS"
    done
  done
done

echo
echo "| N | phi | reference | reference median | this crate median | median ratio | won | p |"
echo "|---|---|---|---|---|---|---|---|"
for key in $(awk '{print $1"_"$2"_"$3}' "$RESULTS" | sort -u -t_ -k1,1n -k2,2n); do
  grep "^${key//_/ } " "$RESULTS" | awk -v key="$key" '
    function median(a, n,   i, j, t) {
      for (i = 1; i <= n; i++) for (j = i + 1; j <= n; j++) if (a[j] < a[i]) { t = a[i]; a[i] = a[j]; a[j] = t }
      return n % 2 ? a[(n + 1) / 2] : (a[n / 2] + a[n / 2 + 1]) / 2
    }
    { n++; r[n] = $4; o[n] = $5; q[n] = $5 / $4; if ($5 > $4) won++ }
    END {
      # One-sided sign test: P(at least `won` wins of n) for a fair coin.
      p = 0; c = 1
      for (k = 0; k <= n; k++) { if (k >= won) p += c; c = c * (n - k) / (k + 1) }
      p /= 2 ^ n
      split(key, f, "_")
      printf "| %s | %s | %s | %.3g | %.3g | %.2f | %d/%d | %.2g |\n", f[1], f[2], f[3], median(r, n), median(o, n), median(q, n), won, n, p
    }'
done
rm -f "$RESULTS"
