#!/usr/bin/env bash
# Paired speed rounds of two builds of the bench examples, alternating (the order flips every
# round), so that a change of the machine's load hits both alike.
# usage: tools/paired-speed.sh ROUNDS OUT OLD_EXAMPLES_DIR NEW_EXAMPLES_DIR
# (each DIR holds release builds of esmc_throughput, edmd_rate and edmd_shear_rate, e.g.
# target/release/examples of two checkouts). Prints one line per binary and round, in
# collisions per CPU-second of the thread.
set -u
rounds=$1; out=$2; old=$3; new=$4; : > "$out"
for r in $(seq 1 $rounds); do
  for which in old new; do
    if [ $((r % 2)) -eq 0 ]; then w=$([ $which = old ] && echo new || echo old); else w=$which; fi
    dir=$([ $w = old ] && echo $old || echo $new)
    a=$($dir/esmc_throughput 3d 100000 5000000 | grep -o '[0-9.e+]* collisions per CPU second' | cut -d' ' -f1)
    b=$($dir/esmc_throughput 2d 100000 5000000 | grep -o '[0-9.e+]* collisions per CPU second' | cut -d' ' -f1)
    c=$($dir/edmd_rate 10976 0.2 cells 5 200000 | grep -o 'per CPU-second [0-9.e+]*' | awk '{print $3}')
    d=$($dir/edmd_shear_rate 11000 3 0.2 5 200000 | grep -o 'median [0-9.e+]* collisions per CPU-second' | awk '{print $2}')
    echo "$r $w esmc3d=$a esmc2d=$b edmd_rate=$c edmd_shear=$d" >> "$out"
  done
done
