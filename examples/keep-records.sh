#!/usr/bin/env bash
# Keeps the records of a sweep folder or a trade study (docs/sweeps.md, "The records alone keep a
# sweep's results"): for each sweep folder its .sweep/ records (the sweep file and base scene, each
# ended case's .status and .result, .partial wall times, refined.tsv) and sweep.csv; for a study
# also specs/, trade.csv, trade.md and pareto.png. No run files, checkpoints or logs: a few kB per
# case, small enough for git (docs/data/). To continue from them on another machine, copy DEST back
# to where the folder was (the sweep file's and base scene's paths must hold the same files) and run
# the same command: the finished cases are not run again.
#   examples/keep-records.sh SRC DEST      (QS=path/to/quicksand if it is not on PATH)
set -euo pipefail
if [ $# -ne 2 ]; then echo "usage: $0 SRC DEST (a sweep folder or a trade study folder)" >&2; exit 2; fi
src=$1 dest=$2
QS=${QS:-quicksand}
keep_sweep() {  # $1 sweep folder, $2 destination (its earlier copy replaced: retired records go too)
  [ -d "$1/.sweep" ] || { echo "$0: $1 is not a sweep folder (no .sweep/)" >&2; exit 2; }
  # the summary first: it writes the record of any finished case that has none (ended before
  # records existed) or whose run file is newer (`run --resume --again`); exit 1 = cases not finished
  "$QS" sweep "$1" --collect > /dev/null || [ $? -eq 1 ] || { echo "$0: $QS sweep $1 --collect failed" >&2; exit 2; }
  rm -rf "$2/.sweep"
  mkdir -p "$2/.sweep"
  for f in sweep.toml base.toml base_path refined.tsv; do [ -f "$1/.sweep/$f" ] && cp "$1/.sweep/$f" "$2/.sweep/"; done
  find "$1/.sweep" -maxdepth 1 \( -name '*.status' -o -name '*.result' -o -name '*.partial' \) -exec cp {} "$2/.sweep/" \;
  [ -f "$1/sweep.csv" ] && cp "$1/sweep.csv" "$2/"
  for s in "$2"/.sweep/*.status; do  # a finished case without a record: named (its run file is unreadable)
    [ -e "$s" ] || continue
    if grep -qx 'exit = 0' "$s" && [ ! -f "${s%.status}.result" ]; then echo "$0: no record of $(basename "${s%.status}")" >&2; fi
  done
  return 0
}
# The records name the base scene by the absolute path it was given; the checkout's own path is
# replaced by @REPO@ so that the copy names no machine (restore: docs/data/README.md).
repo=$(cd "$(dirname "$0")/.." && pwd)
unrepo() { find "$1" \( -name base_path -o -name 'sweep.toml' -o -path '*/specs/*.toml' \) -type f -exec sed -i "s#$repo/#@REPO@/#g" {} +; }
trap 'unrepo "$dest"' EXIT
if [ -d "$src/specs" ]; then  # a trade study: its variants are sweep folders
  rm -rf "$dest/specs"
  mkdir -p "$dest/specs"
  find "$src/specs" -maxdepth 1 -name '*.toml' -exec cp {} "$dest/specs/" \;
  for f in trade.csv trade.md pareto.png; do [ -f "$src/$f" ] && cp "$src/$f" "$dest/"; done
  for d in "$src"/*/; do
    [ -d "$d/.sweep" ] && keep_sweep "${d%/}" "$dest/$(basename "$d")"
  done
else
  keep_sweep "$src" "$dest"
fi
echo "kept $(find "$dest" -name '*.status' | wc -l) ended cases of $src in $dest ($(du -sh "$dest" | cut -f1))"
