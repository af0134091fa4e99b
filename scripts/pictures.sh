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
# cut (draw only what is inside the bounds: a cut-away view)  picture size
table="
dam_break  0.3  -z  -  -  800x600
porosity   1.0  -z  -0.55,0,-0.55,0.55,2.1,0.55  -  800x600
capillary  1.0  -z  -1.55,0,-0.55,1.55,1.5,0.55  -  800x600
wall       1.0  -z  -  -  800x600
comparison 1.0  -z  -1.55,0,-0.55,1.55,1.5,0.55  -  800x600
dam        1.0  -z  -  -  800x600
buoyancy   1.0  -z  -0.75,0,-0.75,0.75,1.6,0.0  cut  800x600
seepage    1.0  -z  -0.55,0,-0.55,0.55,2.1,0.55  -  800x600
siggraph   0.5  -z  -2.85,0,-0.5,2.85,0.95,0.5  -  1200x240
sponge     1.8  -z  -  -  800x600
propeller  2.0  -y  -  -  800x600
fusilli    0.3  -z  -1.45,0,-0.75,1.45,1.4,0.0  cut  800x600
"
want=" $* "
mkdir -p docs/img out/pictures
while read -r scene until axis bounds cut size; do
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
    "$sph" render "$last" --axis="$axis" --width "${size%x*}" --height "${size#*x}" "${view[@]}" --out "$out/png"
    cp "$(ls "$out"/png/*.png | tail -n 1)" "docs/img/$scene.png"
    echo "$scene: t = $until s -> docs/img/$scene.png"
done <<< "$table"
