#!/usr/bin/env bash
# A 4-case sweep on the tiny bed through a real SLURM (slurm-wlm + munge from Debian, started on
# localhost by slurm_local.sh and stopped again), collected, and compared case by case with the
# same sweep run locally: every field but the wall time must be equal. Skipped (77) without SLURM.
# Usage: test_slurm_sweep.sh QUICKSAND
set -euo pipefail
Q=$1
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d /tmp/qs-slurm-XXXXXX)
rc=0
"$here/slurm_local.sh" start "$work" || rc=$?
if [ "$rc" -ne 0 ]; then
  rm -rf "$work"
  if [ "$rc" -eq 77 ]; then
    echo "SKIPPED: SLURM is not installed (setup.sh --clients installs slurm-wlm and munge)"
    # in CI the clients are installed by .ci/run: a missing one is a failure, not a skip
    if [ -n "${CI:-}" ]; then echo "FAIL: CI is set but SLURM is missing"; exit 1; fi
  fi
  exit "$rc"
fi
trap '"$here/slurm_local.sh" stop "$work"; rm -rf "$work"' EXIT
export SLURM_CONF=$work/slurm.conf
cd "$work"
cat > tiny.toml <<SCENE
name = "tiny"
[bed]
count = 150
width = 0.04
[bed.material]
E = 3.37e8
[wall.material]
E = 3.37e8
[settle]
speed = 1e-3
max_time = 1.0
reequilibrate_time = 0.05
cache = "$work/beds"
[run]
max_time = 0.08
[output]
frame_interval = 1e-2
kinematics_interval = 5e-4
checkpoint_interval = 0.01
[render]
enabled = false
SCENE
cat > s.toml <<'SWEEP'
base = "tiny.toml"
[vary]
intruder.zeta = [2, 3]
intruder.psi = [10, 40]
SWEEP
"$Q" sweep s.toml --slurm --cpus-per-task 1 --time 10:00 --submit -o on-slurm
grep -q '^#SBATCH --array=0-3$' on-slurm/sweep.sbatch || { echo "FAIL: the array is not 0-3"; cat on-slurm/sweep.sbatch; exit 1; }
job=$(cat on-slurm/.sweep/slurm/last_job)
for _ in $(seq 1 600); do
  [ -z "$(squeue -h -j "$job" 2>/dev/null)" ] && break
  sleep 0.5
done
[ -z "$(squeue -h -j "$job" 2>/dev/null)" ] || { echo "FAIL: job $job still queued after 300 s"; squeue; exit 1; }
"$Q" sweep on-slurm --collect || { echo "FAIL: not every case finished on SLURM"; cat on-slurm/.sweep/slurm/*.out; exit 1; }
# resubmitting a finished sweep submits nothing
"$Q" sweep s.toml --slurm --submit -o on-slurm | grep -q "nothing to submit" || { echo "FAIL: resubmitted finished cases"; exit 1; }
# --case beyond the cases is refused
set +e; "$Q" sweep on-slurm --case 4 > case.txt 2>&1; st=$?; set -e
[ "$st" -eq 2 ] && grep -q "has 4 cases" case.txt || { echo "FAIL: --case 4 gave $st"; cat case.txt; exit 1; }
# the same sweep locally, compared case by case (the wall time excluded)
"$Q" sweep s.toml -o local -j 2 -q
python3 - on-slurm/sweep.csv local/sweep.csv <<'PY'
import csv, sys
rows = [list(csv.DictReader(open(p))) for p in sys.argv[1:]]
a, b = rows
assert len(a) == len(b) == 4, (len(a), len(b))
for x, y in zip(a, b):
    x.pop("wall_s"); y.pop("wall_s")
    assert x == y, f"differs:\n  slurm {x}\n  local {y}"
    assert x["status"] == "finished", x
print("slurm and local sweeps agree on all", len(a), "cases:", ", ".join(f"{r['intruder.zeta']}/{r['intruder.psi']}: z_max {r['z_max_m']} m" for r in a))
PY
# every array task ran on SLURM (its output file names the case)
[ "$(ls on-slurm/.sweep/slurm/*.out | wc -l)" -eq 4 ] || { echo "FAIL: expected 4 task outputs"; ls on-slurm/.sweep/slurm; exit 1; }
echo "PASS"
