#!/bin/sh
# The reference against LAMMPS on the identical packing (docs/trade.md, issue 12).
#
#   examples/lammps-crosscheck.sh OUT CASE_DIR...
#
# Each CASE_DIR is a finished quicksand run folder (a sweep or trade case: scene.toml and run.h5).
# For each, the same scene is exported to LAMMPS (`quicksand export-scene`: the bed quicksand
# re-equilibrated at the run's density, the intruder at the same release position), run by Debian's
# `lmp` for twice the quicksand run's stop time plus 50 ms, at most the scene's run.max_time
# (LAMMPS has no arrest rule; quicksand's is applied on import, and the two runs can part in the
# late, chaotic phase: at zeta = 2, psi = 35 they agree within 1.4 % in depth to 0.2 s, then
# quicksand stops at 83 mm at 0.25 s and LAMMPS goes on to 95 mm at 0.32 s, past the 0.34 s that
# 1.15 x the stop time gave), imported, and compared. OUT/crosscheck.csv gets one line per case:
# zeta, psi, offset, Z_max and peak speed from both codes, their relative differences, the regimes
# and the wall seconds. A case already in the CSV is skipped, so the script resumes. Then
# OUT/crosscheck.md summarises each (zeta, psi) over its release positions: both codes' mean Z_max
# with its standard deviation, the difference of the means, the per-position (paired) differences'
# mean with its standard error and their spread, and how many regimes agree (issue 12 asks for the
# differences with their spread).
# One instance at a time holds OUT (OUT/.lock, flock): a second is refused, as two would run the
# same case and race on crosscheck.md.
# Needs: quicksand on PATH (or QS=...), lmp (and mpirun with NP > 1), python3, flock (util-linux).
set -eu
QS=${QS:-quicksand}
NP=${NP:-1}
[ $# -ge 2 ] || { echo "usage: $0 OUT CASE_DIR..." >&2; exit 2; }
out=$1
shift
command -v lmp > /dev/null || { echo "$0: lmp (Debian's lammps) is not installed" >&2; exit 2; }
mkdir -p "$out"
exec 9> "$out/.lock"
flock -n 9 || { echo "$0: $out is in use by another lammps-crosscheck.sh (it holds $out/.lock); wait for it or give another OUT" >&2; exit 2; }
csv=$out/crosscheck.csv
[ -f "$csv" ] || echo "case,zeta,psi,offset_m,z_max_quicksand_m,z_max_lammps_m,dz_rel,v_peak_quicksand,v_peak_lammps,dv_rel,regime_quicksand,regime_lammps,wall_quicksand_s,wall_lammps_s" > "$csv"
# Each case is named by its folder's name; OUT/<name>.source records the case it came from, so
# two runs of one name (the same case of two trade variants) cannot share an OUT. Every case is
# checked before any runs.
for case in "$@"; do
  [ -f "$case/scene.toml" ] && [ -f "$case/run.h5" ] || { echo "$0: $case: no scene.toml and run.h5" >&2; exit 2; }
  name=$(basename "$case")
  src=$(cd "$case" && pwd -P)
  if [ -f "$out/$name.source" ] && [ "$(cat "$out/$name.source")" != "$src" ]; then
    echo "$0: $case: $out already holds a case named $name from $(cat "$out/$name.source"); give another OUT" >&2
    exit 2
  fi
done
for case in "$@"; do
  name=$(basename "$case")
  if grep -q "^$name," "$csv"; then echo "$name: done before"; continue; fi
  (cd "$case" && pwd -P) > "$out/$name.source"
  "$QS" info --json "$case/run.h5" > "$out/$name.quicksand.json"
  tmax=$(python3 -c 'import json,sys; q=json.load(open(sys.argv[1])); print(round(min(2 * q["result"]["time"] + 0.05, float(q["parameters"].get("run.max_time", 1e9))), 4))' "$out/$name.quicksand.json")
  deck=$out/$name
  rm -rf "$deck"
  "$QS" export-scene "$case/scene.toml" -o "$deck" --set run.max_time="$tmax" --set output.frame_interval=0.05 > "$out/$name.export.log" 2>&1
  t0=$(date +%s)
  if [ "$NP" -gt 1 ]; then
    (cd "$deck" && OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpirun -np "$NP" lmp -in in.quicksand.lmp -log log.lammps -screen none)
  else
    (cd "$deck" && lmp -in in.quicksand.lmp -log log.lammps -screen none)
  fi
  t1=$(date +%s)
  "$QS" import-lammps "$deck/particles.dump" "$deck/contacts.dump" -o "$deck/run.h5" > "$out/$name.import.log" 2>&1
  "$QS" info --json "$deck/run.h5" > "$out/$name.lammps.json"
  python3 - "$out/$name.quicksand.json" "$out/$name.lammps.json" "$name" "$((t1 - t0))" >> "$csv" << 'EOF'
import json, sys
q, l = (json.load(open(p)) for p in sys.argv[1:3])
par, rq, rl = q["parameters"], q["result"], l["result"]
zq, zl, vq, vl = rq["z_max"], rl["z_max"], rq["v_peak"], rl["v_peak"]
print(",".join(str(x) for x in [sys.argv[3], par["intruder.zeta"], par["intruder.psi"], par.get("intruder.offset", 0),
      zq, zl, (zl - zq) / zq, vq, vl, (vl - vq) / vq, rq["regime"], rl["regime"], rq["wall_seconds"], sys.argv[4]]))
EOF
  tail -n 1 "$csv"
done
python3 - "$csv" > "$out/crosscheck.md.tmp" << 'EOF'
import csv, math, sys
rows = list(csv.DictReader(open(sys.argv[1])))
groups = {}
for r in rows:
    groups.setdefault((float(r["zeta"]), float(r["psi"])), []).append(r)
def msd(x):
    m = sum(x) / len(x)
    return m, (math.sqrt(sum((v - m) ** 2 for v in x) / (len(x) - 1)) if len(x) > 1 else float("nan"))
def mm(m, s):
    return f"{m:.1f}" + ("" if math.isnan(s) else f" +- {s:.1f}")
def pct(x, sign=True):
    return "n/a" if math.isnan(x) else (f"{100 * x:+.1f} %" if sign else f"{100 * x:.1f} %")
# The two codes run the same packing from the same release position, so the differences are
# paired: their SE is sd / sqrt(n) over the positions (n is 2-3 here, so a 95 % interval is
# 12.7 or 4.3 SE wide either side, not 2).
print("| zeta | psi | positions | Z_max quicksand (mm, mean +- sd) | Z_max LAMMPS (mm, mean +- sd) "
      "| difference of the means | per-position difference, mean +- SE | its sd | regimes agree |")
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
for (zeta, psi), g in sorted(groups.items()):
    q = [1e3 * float(r["z_max_quicksand_m"]) for r in g]
    l = [1e3 * float(r["z_max_lammps_m"]) for r in g]
    (mq, sq), (ml, sl) = msd(q), msd(l)
    md, sd = msd([float(r["dz_rel"]) for r in g])
    same = sum(r["regime_quicksand"] == r["regime_lammps"] for r in g)
    print(f"| {zeta:g} | {psi:g} | {len(g)} | {mm(mq, sq)} | {mm(ml, sl)} | {pct(ml / mq - 1)} | {pct(md)} +- "
          f"{pct(sd / math.sqrt(len(g)), False)} | {pct(sd, False)} | {same} of {len(g)} |")
EOF
mv "$out/crosscheck.md.tmp" "$out/crosscheck.md"
cat "$out/crosscheck.md"
