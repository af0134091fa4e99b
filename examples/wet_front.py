"""The wet front of a porous block over time, as a PNG.

Runs a porous scene (the built-in `capillary`: a block between two pools
that draws the water up) and records, every few steps, the height of the
wet front: the highest solid particle whose saturation is above a
threshold, measured from the lowest solid particle at the start. Needs
the `porous_sph` package (`pip install .` at the repository root) and
matplotlib.

    python examples/wet_front.py --radius 0.03 --until 2 --out wet_front.png
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import porous_sph  # noqa: E402


def wet_front(sim, base, threshold):
    """Height in m of the highest wet solid particle above `base` (0 when none is wet)."""
    solid = slice(sim.n_fluid, sim.n_fluid + sim.n_solid)
    wet = sim.saturation[solid] > threshold
    if not wet.any():
        return 0.0
    return float(sim.positions[solid][wet, 1].max() - base)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scene", default="capillary", help="a porous scene (name or file)")
    parser.add_argument("--radius", type=float, default=0.04, help="particle radius in m")
    parser.add_argument("--until", type=float, default=2.0, help="simulated end time in s")
    parser.add_argument("--threshold", type=float, default=0.1, help="saturation that counts as wet")
    parser.add_argument("--every", type=int, default=10, help="steps between samples")
    parser.add_argument("--threads", type=int, default=None, help="worker threads")
    parser.add_argument("--out", default="wet_front.png", help="the PNG to write")
    args = parser.parse_args()

    sim = porous_sph.Simulation(args.scene, radius=args.radius, threads=args.threads)
    if sim.n_solid == 0 or sim.saturation is None:
        parser.error(f"scene {args.scene!r} has no porous solid")
    solid = slice(sim.n_fluid, sim.n_fluid + sim.n_solid)
    base = float(sim.positions[solid][:, 1].min())
    top = float(sim.positions[solid][:, 1].max()) - base

    times, fronts, mean_saturation = [], [], []
    while True:
        times.append(sim.time)
        fronts.append(wet_front(sim, base, args.threshold))
        mean_saturation.append(float(sim.saturation[solid].mean()))
        if sim.time >= args.until * (1 - 1e-9):
            break
        sim.run(steps=args.every)
        if sim.time > args.until:
            break
    summary = sim.summary()

    fig, ax = plt.subplots(figsize=(7, 4.2), dpi=120)
    ax.plot(times, np.array(fronts) * 100, color="tab:blue", label=f"wet front (S > {args.threshold:g})")
    ax.axhline(top * 100, color="0.6", linestyle="--", linewidth=1, label="top of the block")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("height above the block's base (cm)")
    ax.set_ylim(0, top * 100 * 1.08)
    ax.set_xlim(0, max(times))
    sat = ax.twinx()
    sat.plot(times, mean_saturation, color="tab:green", linewidth=1, label="mean saturation")
    sat.set_ylabel("mean saturation of the solid", color="tab:green")
    sat.set_ylim(0, 1)
    lines = ax.get_legend_handles_labels()[0] + sat.get_legend_handles_labels()[0]
    labels = ax.get_legend_handles_labels()[1] + sat.get_legend_handles_labels()[1]
    ax.legend(lines, labels, loc="lower right", fontsize=9)
    ax.set_title(
        f"{sim.name}: r = {sim.particle_radius * 100:g} cm, {sim.n_fluid} fluid / {sim.n_solid} solid particles, "
        f"{summary['steps']} steps",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(args.out)
    print(
        f"{args.out}: wet front at {fronts[-1] * 100:.1f} cm of {top * 100:.1f} cm after {sim.time:.3f} s "
        f"({summary['steps']} steps, {summary['wall_s']:.1f} s of stepping)"
    )


if __name__ == "__main__":
    main()
