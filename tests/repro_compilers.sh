#!/usr/bin/env bash
# Builds tests/pinned_driver.cpp with the simulator's sources under g++ and clang++, -O2 and -O3,
# always with -ffp-contract=off (as CMakeLists.txt does), and prints the pinned scene's hash and
# trajectory numbers for each: docs/verification.md quotes the result.
set -euo pipefail
cd "$(dirname "$0")/.."
out=$(mktemp -d)
for cxx in g++ clang++; do
  command -v "$cxx" > /dev/null || { echo "$cxx: not installed"; continue; }
  for opt in -O2 -O3; do
    "$cxx" -std=c++20 "$opt" -DNDEBUG -ffp-contract=off -I. tests/pinned_driver.cpp sim/world.cpp sim/restitution.cpp \
      sim/material.cpp sim/core.cpp -o "$out/driver" 2> "$out/err" || { echo "$cxx $opt: build failed"; cat "$out/err"; continue; }
    printf '%-8s %-4s %s\n' "$cxx" "$opt" "$("$out/driver")"
  done
done
# the counter-example: fused multiply-adds allowed and generated (-march=native on an FMA machine)
if command -v g++ > /dev/null; then
  g++ -std=c++20 -O3 -DNDEBUG -march=native -ffp-contract=fast -I. tests/pinned_driver.cpp sim/world.cpp \
    sim/restitution.cpp sim/material.cpp sim/core.cpp -o "$out/driver" && \
    printf '%-8s %-4s %s\n' "g++" "-O3 -march=native -ffp-contract=fast" "$("$out/driver")"
fi
rm -rf "$out"
