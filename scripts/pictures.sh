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
# scene  simulated seconds  view axis  view bounds (- : the whole scene)
# cut (draw only what is inside the bounds: a cut-away view)
table="
dam_break  0.3  -z  -  -
porosity   1.0  -z  -0.55,0,-0.55,0.55,2.1,0.55  -
capillary  1.0  -z  -1.55,0,-0.55,1.55,1.5,0.55  -
wall       1.0  -z  -  -
comparison 1.0  -z  -1.55,0,-0.55,1.55,1.5,0.55  -
dam        1.0  -z  -  -
buoyancy   1.0  -z  -0.75,0,-0.75,0.75,1.6,0.0  cut
seepage    1.0  -z  -0.55,0,-0.55,0.55,2.1,0.55  -
siggraph   0.5  -z  -  -
sponge     1.5  -z  -  -
propeller  1.0  -y  -  -
fusilli    1.0  -z  -  -
"
want=" $* "
mkdir -p docs/img out/pictures
while read -r scene until axis bounds cut; do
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
    view=()
    [ "$bounds" != "-" ] && view=(--bounds="$bounds")
    [ "$cut" = cut ] && view+=(--cut)
    "$sph" render "$last" --axis="$axis" --width 800 --height 600 "${view[@]}" --out "$out/png"
    cp "$(ls "$out"/png/*.png | tail -n 1)" "docs/img/$scene.png"
    echo "$scene: t = $until s -> docs/img/$scene.png"
done <<< "$table"
