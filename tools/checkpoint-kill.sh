#!/usr/bin/env bash
# Kills `rheology --checkpoint` with SIGKILL at random moments, restarts it with the same
# flags until it finishes, and checks that its JSON equals that of an uninterrupted run,
# timing fields aside. Usage: tools/checkpoint-kill.sh [KILLS] -- FLAGS...
# Without FLAGS, a short 2D MD run and a short 3D ESMC run with two replicas.
set -euo pipefail
cd "$(dirname "$0")/.."
kills=${1:-5}
shift || true
[ "${1:-}" = "--" ] && shift
cargo build --release --quiet --example rheology
bin=target/release/examples/rheology
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

strip() { # the JSON without its wall-clock fields
  python3 -c 'import json,sys
d=json.load(sys.stdin)
for k in ("wall_seconds","collisions_per_second"): d.pop(k,None)
print(json.dumps(d,sort_keys=True))'
}

check() {
  local flags=("$@")
  "$bin" --json --quiet "${flags[@]}" | strip > "$work/reference.json"
  rm -f "$work/run.ckpt" "$work/notes"
  local started=0 killed=0
  while :; do
    "$bin" --json --checkpoint "$work/run.ckpt" "${flags[@]}" > "$work/out.json" 2>> "$work/notes" &
    local pid=$!
    started=$((started + 1))
    if [ "$killed" -lt "$kills" ]; then
      sleep "0.$((RANDOM % 9 + 1))"
      if kill -9 "$pid" 2>/dev/null; then
        wait "$pid" 2>/dev/null || true
        killed=$((killed + 1))
        continue
      fi
    fi
    wait "$pid"
    break
  done
  strip < "$work/out.json" > "$work/resumed.json"
  if cmp -s "$work/reference.json" "$work/resumed.json"; then
    local resumed
    resumed=$(grep -c "note: continuing from" "$work/notes" || true)
    echo "same JSON after $killed kills in $started starts ($resumed continued from a" \
      "checkpoint): ${flags[*]}"
  else
    echo "DIFFERENT JSON after $killed kills: ${flags[*]}"
    diff <(tr ',' '\n' < "$work/reference.json") <(tr ',' '\n' < "$work/resumed.json") | head -20
    return 1
  fi
}

if [ $# -gt 0 ]; then
  check "$@"
else
  check --method md --dim 2 --phi 0.2 --alpha 0.9 --particles 2000 --warmup 50 \
    --collisions-per-particle 1500 --windows 20 --seed 3
  check --method esmc --dim 3 --phi 0.1 --alpha 0.7 --particles 40000 --replicas 2 \
    --warmup 30 --collisions-per-particle 400 --windows 20 --seed 5
fi
