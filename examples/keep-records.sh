#!/usr/bin/env bash
# Keeps the records of a sweep folder or a trade study (docs/sweeps.md, "The records alone keep a
# sweep's results"): for each sweep folder its .sweep/ records (the sweep file and base scene, each
# ended case's .status and .result, .partial wall times, refined.tsv) and sweep.csv; for a study
# also specs/, trade.csv, trade.md and pareto.png. No run files, checkpoints or logs: a few kB per
# case, small enough for git (docs/data/). To continue from them on another machine, copy DEST back
# to where the folder was (the sweep file's and base scene's paths must hold the same files) and run
# the same command: the finished cases are not run again.
#   examples/keep-records.sh SRC DEST
set -euo pipefail
if [ $# -ne 2 ]; then echo "usage: $0 SRC DEST (a sweep folder or a trade study folder)" >&2; exit 2; fi
src=$1 dest=$2
keep_sweep() {  # $1 sweep folder, $2 destination
  [ -d "$1/.sweep" ] || { echo "$0: $1 is not a sweep folder (no .sweep/)" >&2; exit 2; }
  mkdir -p "$2/.sweep"
  for f in sweep.toml base.toml base_path refined.tsv; do [ -f "$1/.sweep/$f" ] && cp "$1/.sweep/$f" "$2/.sweep/"; done
  find "$1/.sweep" -maxdepth 1 \( -name '*.status' -o -name '*.result' -o -name '*.partial' \) -exec cp {} "$2/.sweep/" \;
  [ -f "$1/sweep.csv" ] && cp "$1/sweep.csv" "$2/"
  return 0
}
if [ -d "$src/specs" ]; then  # a trade study: its variants are sweep folders
  mkdir -p "$dest/specs"
  cp "$src"/specs/*.toml "$dest/specs/"
  for f in trade.csv trade.md pareto.png; do [ -f "$src/$f" ] && cp "$src/$f" "$dest/"; done
  for d in "$src"/*/; do
    [ -d "$d/.sweep" ] && keep_sweep "${d%/}" "$dest/$(basename "$d")"
  done
else
  keep_sweep "$src" "$dest"
fi
echo "kept $(find "$dest" -name '*.status' | wc -l) ended cases of $src in $dest ($(du -sh "$dest" | cut -f1))"
