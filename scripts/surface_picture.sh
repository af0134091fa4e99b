#!/usr/bin/env bash
# The README's surface picture: the dam scene at its default resolution,
# run to 1 s with --surface, drawn from the side with the fluid as its
# reconstructed surface (sph render --surface), to docs/img/dam_surface.png.
#
#   scripts/surface_picture.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p sph-cli
sph=target/release/sph
out=out/pictures/dam_surface
rm -rf "$out"
"$sph" run dam --until 1 --format csv --every 1000000 --surface --out "$out" \
    --summary "$out/summary.json" -q
last=$(ls "$out"/frame_*.csv | tail -n 1)
"$sph" render "$last" --surface --axis=-z --width 800 --height 600 --out "$out/png"
mkdir -p docs/img
cp "$(ls "$out"/png/*.png | tail -n 1)" docs/img/dam_surface.png
echo "dam: t = 1 s with its surface -> docs/img/dam_surface.png"
