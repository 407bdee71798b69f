#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, -fsanitize=fuzzer,address,undefined) in build-fuzz and runs
# each for FUZZ_SECONDS (default 45) from seed corpora: the example scenes, PNGs and the LAMMPS data
# file of the repository, and a real run's checkpoint, cached bed and run.h5 (made here with the
# Release binary QUICKSAND, default build/bin/quicksand). Prints each target's executions; exits
# non-zero on the first crash (the reproducer is left in build-fuzz/crash-*).
set -euo pipefail
cd "$(dirname "$0")/../.."
secs=${FUZZ_SECONDS:-45}
qs=${QUICKSAND:-build/bin/quicksand}
CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DQS_FUZZ=ON \
  -DQS_BUILD_TESTS=OFF -DQS_WITH_GL=OFF > build-fuzz.log
cmake --build build-fuzz -j2 --target fuzz_scene fuzz_state fuzz_png fuzz_lammps fuzz_h5md >> build-fuzz.log
seeds=build-fuzz/seeds
rm -rf "$seeds" && mkdir -p "$seeds"/{scene,state,png,lammps,h5md}
cp examples/*.toml assets/experiments/*.toml "$seeds/scene/"
printf 'name = "x"\n\n--set\nbed.count=100\nintruder.psi=3\n' > "$seeds/scene/with-set"
find . -path ./build-fuzz -prune -o -name '*.png' -size -200k -print | head -20 | xargs -r -I{} cp {} "$seeds/png/" || true
head -c 20000 examples/beds/bed8k_settled.data > "$seeds/lammps/bed8k_head.data"
printf 't\n\n1 atoms\n0 1 xlo xhi\n0 1 ylo yhi\n\nAtoms # sphere\n\n1 1 0.01 1 0.5 0.5 0\n' > "$seeds/lammps/one.data"
printf '\x01\x00\x02\x03\x02\x02\x01' > "$seeds/h5md/patch"
# a real run: a small bed, a checkpoint (the state readers take "kind byte, fix byte, file")
work=$(mktemp -d)
cat > "$work/s.toml" <<TOML
name = "seed"
[bed]
count = 8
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
for t in scene state png lammps h5md; do
  mkdir -p "build-fuzz/corpus/$t"
  log="build-fuzz/fuzz_$t.log"
  if ! build-fuzz/bin/fuzz_$t -max_total_time="$secs" -timeout=20 -rss_limit_mb=3072 -max_len=65536 \
      -print_final_stats=1 -artifact_prefix=build-fuzz/ "build-fuzz/corpus/$t" "$seeds/$t" > "$log" 2>&1; then
    tail -40 "$log"
    echo "fuzz_$t: CRASH (reproducer in build-fuzz/)" >&2
    exit 1
  fi
  echo "fuzz_$t: $(grep -o 'stat::number_of_executed_units: [0-9]*' "$log" | grep -o '[0-9]*$') executions in ${secs} s, no crash"
done
