#!/bin/bash
# Threads.RunFilesAreBitwiseTheSameForOneTwoAndThreeThreads: a real run of a small scene
# (re-equilibration and the run with contacts written, rebuilds and reorders) at 1 thread,
# and at 2 and 3 threads with a grain of one particle (so every loop is split), gives run.h5 files
# equal object by object, bitwise (tests/threads/compare_h5.py), except the two /parameters that
# say how it was run and the timings in /result. usage: run_h5_threads.sh QUICKSAND PYTHON
set -euo pipefail
Q=$(readlink -f "$1")
PY=${2:-/usr/bin/python3}
if ! "$PY" -c "import h5py" 2>/dev/null; then
  echo "h5py is not installed for $PY (setup.sh installs python3-h5py); skipped"
  [ -n "${CI:-}" ] && exit 1
  exit 77
fi
D=$(mktemp -d /tmp/qs-threads-h5.XXXXXX)
trap 'rm -rf "$D"' EXIT
cat > "$D/s.toml" <<TOML
name = "threads"
[bed]
count = 300
width = 0.05
[bed.material]
E = 3.37e8
[wall.material]
E = 3.37e8
[settle]
speed = 1e-3
max_time = 1.0
[run]
max_time = 0.03
[output]
contacts = true
frame_interval = 5e-3
kinematics_interval = 5e-4
[render]
enabled = false
TOML
# the bed is settled once (bed settling across thread counts: Threads.BedSettlingIsBitwiseTheSame)
"$Q" bed "$D/s.toml" --set settle.cache="$D/beds" > "$D/bed.log" 2>&1 || { cat "$D/bed.log"; exit 1; }
for t in 1 2 3; do
  grain=1
  [ $t = 1 ] && grain=2000
  mkdir -p "$D/t$t"
  "$Q" run "$D/s.toml" --set settle.cache="$D/beds" --set run.threads=$t --set run.parallel_grain=$grain \
    -o "$D/t$t/out" > "$D/t$t/log" 2>&1 || { cat "$D/t$t/log"; exit 1; }
done
rc=0
for t in 2 3; do
  echo "1 thread vs $t threads:"
  "$PY" "$(dirname "$0")/compare_h5.py" "$D/t1/out/run.h5" "$D/t$t/out/run.h5" \
    --ignore-attr /parameters@run.threads --ignore-attr /parameters@run.parallel_grain \
    --ignore-attr /result@wall_seconds --ignore-attr /result@particle_steps_per_s \
    --ignore-attr-prefix /result@stage_seconds. || rc=1
done
exit $rc
