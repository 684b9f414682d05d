# Sourced by benches/reference_edmd.sh and benches/edmd_counts.sh: builds configured copies
# of the reference code (REF: a checkout of github.com/FSmallenburg/EDMD; WORK: where the
# copies go; CFLAGS: the flags of its Makefiles). The reference code is never copied into
# this crate.

# A copy of the variant's source with the run's globals set, compiled; prints the binary.
build_reference() {
  local variant=$1 n=$2 phi=$3 maxtime=$4
  local name lower
  lower=$(echo "$variant" | tr '[:upper:]' '[:lower:]')
  name="md${variant}_${n}_${phi}_${maxtime}"
  local dir="$WORK/$lower" src="$REF/$variant/md$variant.c"
  mkdir -p "$dir"
  cp "$REF/$variant/md$variant.h" "$dir/"
  cp "$REF/Grow/mt19937ar.c" "$dir/"
  if [ ! -x "$dir/$name" ] || [ "$src" -nt "$dir/$name" ]; then
    sed -E \
      -e "s/^double maxtime = [^;]*;/double maxtime = $maxtime;/" \
      -e "s/^double writeinterval = [^;]*;/double writeinterval = $maxtime;/" \
      -e "s/^int initialconfig = [^;]*;/int initialconfig = 1;/" \
      -e "s/^double packfrac = [^;]*;/double packfrac = $phi;/" \
      -e "s/^int N = [^;]*;/int N = $n;/" \
      -e "s/^const int usethermostat = [^;]*;/const int usethermostat = 0;/" \
      -e "s/^int makesnapshots = [^;]*;/int makesnapshots = 0;/" \
      "$src" > "$dir/$name.c"
    for line in "double maxtime = $maxtime;" "int initialconfig = 1;" \
      "double packfrac = $phi;" "int N = $n;" "const int usethermostat = 0;"; do
      grep -q "^$line" "$dir/$name.c" || { echo "could not set '$line' in $src" >&2; exit 1; }
    done
    gcc $CFLAGS -I"$dir" "$dir/$name.c" -o "$dir/$name" -lm
  fi
  echo "$dir/$name"
}

