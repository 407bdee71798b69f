#!/usr/bin/env bash
# Runs the libFuzzer targets (tests/fuzz, clang, -fsanitize=fuzzer,address,undefined) from seed
# corpora: the example scenes and sweeps, the benchmark LAMMPS data file (a prefix), the
# repository's PNGs, LAMMPS dumps and a kinematics file in the layout export-scene's deck writes,
# and a real run's cached bed and checkpoint (made here with the Release binary QUICKSAND, default
# build/bin/quicksand). Each target runs FUZZ_RUNS inputs (default 20000), or at most FUZZ_SECONDS
# (default 120) if that comes first; the counts go to FUZZ_BUILD/fuzz-summary.txt. Exits non-zero on
# the first crash (the reproducer is left as FUZZ_BUILD/crash-*).
#   FUZZ_BUILD  the build tree (default build-fuzz; configured and built here unless FUZZ_NO_BUILD=1)
#   FUZZ_OUT    where the seeds, corpora, logs, the summary and crash reproducers go (default FUZZ_BUILD)
#   FUZZ_TARGETS  which targets (default: all seven)
#   FUZZ_MAX_LEN  the largest input (default 65536; the PNG target takes at most 16384: see below)
#   FUZZ_SEED   libFuzzer's -seed (default 1: the same inputs in the same order on every run of the
#               same code, so that CI cannot turn red by luck on an unrelated change; 0 lets libFuzzer
#               pick one, for the long runs that look for crashes: docs/faults.md, "Fuzzing")
set -euo pipefail
cd "$(dirname "$0")/../.."
runs=${FUZZ_RUNS:-20000}
secs=${FUZZ_SECONDS:-120}
seed=${FUZZ_SEED:-1}
qs=${QUICKSAND:-build/bin/quicksand}
bt=${FUZZ_BUILD:-build-fuzz}
targets=${FUZZ_TARGETS:-scene sweep state lammps dump h5md png}
out=${FUZZ_OUT:-$bt}
mkdir -p "$out"
if [ "${FUZZ_NO_BUILD:-0}" != 1 ]; then
  CC=clang CXX=clang++ cmake -S . -B "$bt" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DQS_FUZZ=ON \
    -DQS_BUILD_TESTS=OFF -DQS_WITH_GL=OFF > "$bt.log"
  cmake --build "$bt" -j2 --target $(for t in $targets; do printf 'fuzz_%s ' "$t"; done) >> "$bt.log"
fi
seeds=$out/seeds
rm -rf "$seeds" && mkdir -p "$seeds"/{scene,sweep,state,png,lammps,dump,h5md}
cp examples/*.toml assets/experiments/*.toml "$seeds/scene/"
rm -f "$seeds/scene/bed8k.toml"  # reads the 8,000-atom file at every input: the LAMMPS reader has its own target
cp examples/sweep*.toml "$seeds/sweep/"
printf 'name = "x"\n\n--set\nbed.count=100\nintruder.psi=3\n' > "$seeds/scene/with-set"
printf '[vary]\nintruder.psi = { from = 1, to = 100, n = 3, scale = "log" }\n[set]\nrun.max_time = 0.1\n' > "$seeds/sweep/range"
find . -path "./$bt" -prune -o -path "./$out" -prune -o -path ./build -prune -o -name '*.png' -size -16k -print | head -20 |
  xargs -r -I{} cp {} "$seeds/png/" || true
# small PNGs of each colour type the reader converts (grey, RGB with a text chunk, palette, grey +
# alpha, RGBA; 8 bits): a seed decodes in microseconds
python3 - "$seeds/png" <<'PY'
import struct, sys, zlib
def chunk(t, d): return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d))
def png(name, w, h, ctype, bpp, extra=b"", interlace=0):
    rows = b"".join(b"\0" + bytes((x * 37 + y * 11 + c) % 256 for x in range(w) for c in range(bpp)) for y in range(h))
    body = chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, ctype, 0, 0, interlace)) + extra
    open(sys.argv[1] + "/" + name, "wb").write(b"\x89PNG\r\n\x1a\n" + body + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))
png("grey.png", 5, 4, 0, 1)
png("rgb-text.png", 6, 3, 2, 3, chunk(b"tEXt", b"Comment\0fuzz seed"))
png("palette.png", 4, 4, 3, 1, chunk(b"PLTE", bytes(range(48 * 3 % 256))[:48]))
png("grey-alpha.png", 3, 3, 4, 2)
png("rgba.png", 4, 2, 6, 4)
PY
head -c 20000 examples/beds/bed8k_settled.data > "$seeds/lammps/bed8k_head.data"
printf 't\n\n1 atoms\n0 1 xlo xhi\n0 1 ylo yhi\n\nAtoms # sphere\n\n1 1 0.01 1 0.5 0.5 0\n' > "$seeds/lammps/one.data"
# a two-grain deck's files, as fuzz_dump splits them: intruder.txt 0x01 particles.dump 0x01 contacts.dump
{
  printf '0 0 0.05 0 -0.0001 0\n10 0.0001 0.04999 -0.1 -0.0002 1\n20 0.0002 0.04998 -0.1 -0.0002 2\n\001'
  printf 'ITEM: TIME\n0\nITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS ff fm pp\n0 0.08\n0 0.02\n-0.5 0.5\n'
  printf 'ITEM: ATOMS id type radius x y vx vy omegaz\n1 1 0.0025 0.01 0.0025 0 0 0\n2 1 0.0025 0.015 0.0025 0 0 0\n3 2 0.005 0.0125 0.01 0 0 0\n\001'
  printf 'ITEM: TIMESTEP\n0\nITEM: NUMBER OF ENTRIES\n1\nITEM: BOX BOUNDS ff fm pp\n0 0.08\n0 0.02\n-0.5 0.5\n'
  printf 'ITEM: ENTRIES c_pi[1] c_pi[2] c_pl[1] c_pl[2]\n1 3 0.0074 0.01\n'
} > "$seeds/dump/deck"
printf '\x01\x00\x02\x03\x02\x02\x01' > "$seeds/h5md/patch"
# a real run: a small bed, a checkpoint (the state readers take "kind byte, fix byte, file")
work=$(mktemp -d)
cat > "$work/s.toml" <<TOML
name = "seed"
[bed]
count = 40
width = 0.03
[settle]
speed = 1e-2
cache = "$work/beds"
density = 490.0
[intruder]
psi = 10.0
[run]
max_time = 0.002
[output]
checkpoint_interval = 0.001
[render]
enabled = false
TOML
"$qs" run "$work/s.toml" -q -o "$work/out" > /dev/null
{ printf '\x00\x01'; cat "$work"/beds/*.bed; } > "$seeds/state/bed"
{ printf '\x02\x01'; cat "$work/out/checkpoint.bin"; } > "$seeds/state/checkpoint"
rm -rf "$work"
export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
summary=$out/fuzz-summary.txt
: > "$summary"
for t in $targets; do
  mkdir -p "$out/corpus/$t"
  log="$out/fuzz_$t.log"
  max_len=${FUZZ_MAX_LEN:-65536}
  # a PNG of more than 16 KiB only makes each input slower to decode (the header, chunk and
  # zlib paths are all reachable below it)
  if [ "$t" = png ] && [ "$max_len" -gt 16384 ]; then max_len=16384; fi
  t0=$(date +%s)
  if ! "$bt/bin/fuzz_$t" -seed="$seed" -runs="$runs" -max_total_time="$secs" -timeout=20 -rss_limit_mb=3072 -max_len="$max_len" \
      -close_fd_mask=1 -print_final_stats=1 -artifact_prefix="$out/" "$out/corpus/$t" "$seeds/$t" > "$log" 2>&1; then
    tail -60 "$log"
    echo "fuzz_$t: CRASH (reproducer in $out/)" >&2
    exit 1
  fi
  n=$(grep -o 'stat::number_of_executed_units: [0-9]*' "$log" | grep -o '[0-9]*$')
  echo "fuzz_$t: $n executions in $(($(date +%s) - t0)) s (seed $seed), no crash" | tee -a "$summary"
done
