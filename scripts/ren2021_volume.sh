#!/usr/bin/env bash
# The volume behaviour of both porous models where fluid enters the solid
# (docs/benchmarks.md, "Volume where fluid enters the solid"): the
# comparison scene's slow and fast variants, this paper's method and Ren et
# al. 2021's, at r = 4 cm for 2 s, CSV frames every 0.1 s; then the pools'
# mean surface height and the occupied and absorbed volume per frame
# (scripts/pool_volume.py) and pictures of both at 1 s and 2 s.
#
# At 4 cm a ren2021 variant's permeability is scaled by (4 cm / 2 cm)^2:
# its exchange per step scales with 1/h^2 (docs/ren2021.md), so the rates
# act as they do at the variants' own 2 cm.
#
#   scripts/ren2021_volume.sh [OUT_DIR]     (default: out/ren2021-volume)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p sph-cli
sph=target/release/sph
out=${1:-out/ren2021-volume}
r=0.04
mkdir -p "$out" docs/img/ren2021 docs/bench
for v in slow fast ren-slow ren-fast; do
    scene=scenes/comparison/$v.json
    if [[ $v == ren-* ]]; then
        python3 - "$scene" "$out/$v.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["Configuration"]["PIISPH"]["ren2021"]["permeability"] *= 4.0
json.dump(s, open(sys.argv[2], "w"), indent=1)
PY
        scene=$out/$v.json
    fi
    rm -rf "${out:?}/$v"
    "$sph" run "$scene" --radius $r --until 2.0 --every 100 --threads 2 --format csv \
        --out "$out/$v" --summary "$out/$v-summary.json" -q
done
python3 scripts/pool_volume.py --radius $r --out docs/bench/ren2021-volume.csv \
    --svg docs/img/ren2021/pool-height.svg \
    ours-slow="$out/slow" ren-slow="$out/ren-slow" ours-fast="$out/fast" ren-fast="$out/ren-fast"
for v in slow ren-slow; do
    "$sph" render "$out/$v/frame_00010.csv" "$out/$v/frame_00020.csv" --axis=-z \
        --width 640 --height 360 --bounds=-1.55,0,-0.55,1.55,1.3,0.55 --out "$out/$v/png" -q
    cp "$out/$v/png/frame_00010.png" "docs/img/ren2021/$v-1s.png"
    cp "$out/$v/png/frame_00020.png" "docs/img/ren2021/$v-2s.png"
done
