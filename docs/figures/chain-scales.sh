#!/bin/sh
# Makes docs/figures/chain-scales.png: one frame of the quick scene (the intruder a few diameters
# down) drawn with each force-chain scale, side by side: mean (|Fn| / the frame's <Fn>), fixed
# (|Fn| / 10 mN, the same in every frame) and lithostatic (|Fn| / F_lith(z), the weight a contact
# bears at its depth), all at the default threshold 1.5; and docs/figures/chain-threshold-t0.png:
# the bed at rest (t = 0) with threshold 0 (every contact: hatching) and the default 1.5.
# Usage, from the repository: docs/figures/chain-scales.sh [path/to/quicksand]  (about a minute;
# needs ffmpeg for the montage)
set -eu
Q=${1:-build/bin/quicksand}
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$Q" run -q -o "$work/run" --set render.enabled=false --set run.max_time=0.12
frame=${FRAME:-12}
# wide enough for the chain legend, which says which scale each panel uses (a bed-fitted 480 px
# picture has no room for it)
width=${WIDTH:-960}
for scale in mean fixed lithostatic; do
  force=0
  [ "$scale" = fixed ] && force=0.01
  "$Q" render "$work/run" -o "$work/$scale" --first "$frame" --last "$frame" --chain-scale "$scale" --width "$width" \
    --chain-force "$force"
done
name=$(printf 'frame_%06d.png' "$frame")
ffmpeg -v error -y -i "$work/mean/$name" -i "$work/fixed/$name" -i "$work/lithostatic/$name" \
  -filter_complex hstack=inputs=3 "$here/chain-scales.png"
for t in 0 1.5; do
  "$Q" render "$work/run" -o "$work/t0-$t" --first 0 --last 0 --chain-threshold "$t" --width "$width"
done
ffmpeg -v error -y -i "$work/t0-0/frame_000000.png" -i "$work/t0-1.5/frame_000000.png" \
  -filter_complex hstack=inputs=2 "$here/chain-threshold-t0.png"
echo "wrote $here/chain-scales.png and $here/chain-threshold-t0.png"
