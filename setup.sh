#!/usr/bin/env bash
# quicksand set-up: installs the Debian 12 packages the build and the tests need.
# Usage: ./setup.sh [--clients]. Idempotent: only what is missing is installed. As root it runs apt-get itself;
# otherwise it prints the exact command to run.
#   ./setup.sh            what the build and the tests need
#   ./setup.sh --clients  also the optional real clients the interoperability tests drive (without
#                         them those tests skip with a message; .ci/run installs them, so in CI they run),
#                         and clang with its sanitizer and libFuzzer runtime for .ci/run's ASan build
set -euo pipefail

clients=0
for arg in "$@"; do
  case "$arg" in
    --clients) clients=1 ;;
    *) echo "setup: unknown option '$arg'; allowed: --clients" >&2; exit 2 ;;
  esac
done

packages=(
  build-essential cmake ninja-build pkg-config git clang-format
  libeigen3-dev        # small fixed-size linear algebra
  libosmesa6-dev       # off-screen OpenGL (renderer)
  libegl-dev libegl-mesa0 libgles-dev  # EGL surfaceless backend (renderer)
  libpng-dev           # PNG frames
  libhdf5-dev          # HDF5 / H5MD output
  zlib1g-dev           # crc32 checksums of checkpoints and cached beds
  libgtest-dev libgmock-dev  # tests
  libbenchmark-dev     # micro-benchmarks
  libtomlplusplus-dev  # scene files
  libcli11-dev         # command line
  libstb-dev fonts-dejavu-core  # text in renders (stb_truetype, DejaVu Sans)
  libfmt-dev           # formatting
  python3 python3-h5py python3-numpy  # optional format round-trip tests
)
client_packages=(
  ffmpeg               # run.mp4 at the end of a run; its test checks the video with ffprobe
  lammps openmpi-bin   # the LAMMPS engine (docs/lammps-engine.md) and the benchmark comparison
  slurm-wlm munge      # sweeps as SLURM job arrays: tests/slurm starts a single-node SLURM on localhost
  paraview python3-paraview  # Interop.ParaView: pvbatch opens run.xdmf (docs/interop.md)
  xvfb xauth           # Debian's pvbatch renders through X: a virtual display
  python3-mdanalysis   # Interop.MDAnalysis reads the mdanalysis export
  clang libclang-rt-14-dev llvm  # .ci/run's ASan + UBSan build and libFuzzer targets (llvm: the symbolizer for their reports)
)
if [ "$clients" -eq 1 ]; then packages+=("${client_packages[@]}"); fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

cmd="apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends ${missing[*]}"
if [ "$(id -u)" -ne 0 ]; then
  echo "setup: missing packages: ${missing[*]}" >&2
  echo "setup: run as root:  $cmd" >&2
  exit 1
fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
