#!/usr/bin/env bash
# Smoke run of every scene's default variant at its default resolution:
# 0.2 s of simulated time each, no frames, and a check of each summary
# (finite, no particle lost or ejected). Prints one line per scene and exits
# non-zero if any failed. Takes about 10-20 minutes on 2 cores.
#
#   scripts/smoke.sh [OUT_DIR] [SECONDS]      (defaults: out/smoke, 0.2)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/smoke}
until=${2:-0.2}
cargo build --release -q -p sph-cli
sph=target/release/sph
mkdir -p "$out"
# Each family's default (a directory's default.json) and the stand-alone files.
scenes=$(cd scenes && { ls -d */ | sed 's#/$##'; ls *.json | sed 's/\.json$//'; } | sort -u)
failed=0
printf '%-12s %8s %8s %7s %9s %10s %9s %8s\n' scene fluid solid steps "wall s" "ρ err max%" "max m/s" status
for scene in $scenes; do
    summary="$out/$scene.json"
    if "$sph" run "$scene" --until "$until" --format none --summary "$summary" -q \
        > "$out/$scene.log" 2>&1; then
        status=ok
    else
        status="exit $?"
    fi
    if [ -f "$summary" ]; then
        line=$(python3 - "$summary" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
bad = []
if not s.get("finite", False): bad.append("not finite")
if s.get("particles_outside_domain", 0): bad.append("lost %d" % s["particles_outside_domain"])
if s.get("ejected_particles", 0): bad.append("ejected %d" % s["ejected_particles"])
print(s["fluid_particles"], s["solid_particles"], s["steps"], "%.1f" % s["wall_s"],
      "%.4f" % s["density_error_avg_percent_run_max"], "%.3f" % s["max_speed"],
      ",".join(bad) or "-")
PY
)
        read -r fluid solid steps wall err speed bad <<< "$line"
        [ "$bad" != "-" ] && status="$status ($bad)"
    else
        fluid=- solid=- steps=- wall=- err=- speed=-
        status="$status (no summary)"
    fi
    [ "$status" = ok ] || failed=$((failed + 1))
    printf '%-12s %8s %8s %7s %9s %10s %9s %8s\n' "$scene" "$fluid" "$solid" "$steps" "$wall" "$err" "$speed" "$status"
done
if [ "$failed" -gt 0 ]; then
    echo "$failed scene(s) failed; logs in $out/" >&2
    exit 1
fi
