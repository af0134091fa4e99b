#!/usr/bin/env bash
# The README's pictures: each scene's default variant at its default
# resolution, run to the time its phenomenon shows, drawn from the side
# (-z) or from above (-y), written to docs/img/NAME.png.
#
#   scripts/pictures.sh [SCENE ...]        (default: all of them)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p sph-cli
sph=target/release/sph
# scene  simulated seconds  view axis
table="
dam_break  0.3  -z
porosity   1.0  -z
capillary  1.0  -z
wall       1.0  -z
comparison 1.0  -z
dam        1.0  -z
buoyancy   1.0  -y
seepage    1.0  -z
siggraph   0.5  -z
sponge     1.5  -z
propeller  1.0  -y
fusilli    1.0  -z
"
want=" $* "
mkdir -p docs/img out/pictures
while read -r scene until axis; do
    [ -z "$scene" ] && continue
    if [ $# -gt 0 ] && [[ "$want" != *" $scene "* ]]; then continue; fi
    if ! "$sph" scenes | grep -q "^$scene\b"; then
        echo "$scene: not in the catalogue, skipped" >&2
        continue
    fi
    out="out/pictures/$scene"
    rm -rf "$out"
    "$sph" run "$scene" --until "$until" --format csv --every 1000000 --out "$out" \
        --summary "$out/summary.json" -q
    last=$(ls "$out"/frame_*.csv | tail -n 1)
    "$sph" render "$last" --axis="$axis" --width 800 --height 600 --out "$out/png"
    cp "$(ls "$out"/png/*.png | tail -n 1)" "docs/img/$scene.png"
    echo "$scene: t = $until s -> docs/img/$scene.png"
done <<< "$table"
