#!/usr/bin/env python3
"""Writes the scene catalogue of the paper (Böttcher et al. 2025, Table 1)
into this directory: every scene the loader can express (boxes, and blocks
cut to a helix), each
variant at the default resolution and one `paper.json` per scene at Table 1's
particle radius.  Run it from anywhere (`python3 scenes/generate_catalogue.py`);
it rewrites the files it owns and nothing else.  See `scenes/README.md`.

Units are SI: E from kPa to Pa, the fluid's 20 Pa s with rho 1000 as the
kinematic viscosity 0.02 m^2/s.  Sampling (docs/model.md §1): a block gets
round((end - start)/2r) - 1 particles per axis, centred in the block.
"""

import json
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))
# Scenes whose default also lives at `NAME.json` (older paths).
TOP_LEVEL_COPIES = ("capillary", "seepage")

# ---------------------------------------------------------------- helpers


def num(x):
    """A number without binary noise (0.3, not 0.30000000000000004)."""
    if isinstance(x, bool) or isinstance(x, int):
        return x
    if 1e-15 < abs(x) < 1e-3:
        # Small coefficients (a permeability in m^2): 9 significant digits.
        return float(f"{x:.9g}")
    y = round(x, 9)
    if y == int(y) and abs(y) < 1e15:
        return float(int(y))
    return y


def clean(v):
    if isinstance(v, dict):
        return {k: clean(x) for k, x in v.items()}
    if isinstance(v, list):
        return [clean(x) for x in v]
    if isinstance(v, float):
        return num(v)
    return v


def dumps(v, indent=0):
    """JSON with objects indented and number arrays on one line."""
    pad = "\t" * indent
    if isinstance(v, dict):
        if not v:
            return "{}"
        items = [
            f'{pad}\t{json.dumps(k)}: {dumps(x, indent + 1)}' for k, x in v.items()
        ]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(v, list):
        if all(not isinstance(x, (dict, list)) for x in v):
            return "[ " + ", ".join(json.dumps(x) for x in v) + " ]"
        items = [f"{pad}\t{dumps(x, indent + 1)}" for x in v]
        return "[\n" + ",\n".join(items) + "\n" + pad + "]"
    return json.dumps(v)


def write(rel, scene):
    path = os.path.join(HERE, rel)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    text = dumps(clean(scene)) + "\n"
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)
    print("wrote", rel)


def axis_counts(start, end, r):
    """Particles per axis of a block (the loader's rule)."""
    # Rust's f64::round (half away from zero), not Python's round.
    return [max(math.floor((end[a] - start[a]) / (2 * r) + 0.5) - 1, 0) for a in range(3)]


def count(start, end, r):
    """Particles of a block (the loader's rule)."""
    n = 1
    for c in axis_counts(start, end, r):
        n *= c
    return n


# ---------------------------------------------------------------- helix shapes
# A block's optional "shape" keeps the block's lattice points inside (or,
# with "keep": "outside", outside) a twisted helix: `blades` strips from the
# axis out to `radius`, `thickness` thick, the cross-section turned by
# 2 pi turns s at s = (axial coordinate from `center`) / length.  The same
# arithmetic, in the same order, as sph-core/src/scene/helix.rs, so that the
# counts below are the loader's.


def helix_inside(shape):
    """The helix's inside test and its bounding box (lo, hi)."""
    axis = shape["axis"]
    largest = max(abs(c) for c in axis)
    axis = [c / largest for c in axis]
    norm = math.sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2])
    u = [axis[0] / norm, axis[1] / norm, axis[2] / norm]
    k = 0
    for a in (1, 2):
        if abs(u[a]) < abs(u[k]):
            k = a
    w = [0.0, 0.0, 0.0]
    w[k] = 1.0
    along = w[0] * u[0] + w[1] * u[1] + w[2] * u[2]
    e = [w[0] - along * u[0], w[1] - along * u[1], w[2] - along * u[2]]
    m = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
    e1 = [e[0] / m, e[1] / m, e[2] / m]
    e2 = [
        u[1] * e1[2] - u[2] * e1[1],
        u[2] * e1[0] - u[0] * e1[2],
        u[0] * e1[1] - u[1] * e1[0],
    ]
    c0, c1, c2 = shape["center"]
    length, radius, thickness = shape["length"], shape["radius"], shape["thickness"]
    blades = shape.get("blades", 2)
    twist = 2 * math.pi * shape["turns"] / length
    offsets = [2 * math.pi * b / blades for b in range(blades)]
    half = 0.5 * thickness

    def inside(x, y, z):
        d0, d1, d2 = x - c0, y - c1, z - c2
        a = d0 * u[0] + d1 * u[1] + d2 * u[2]
        if not abs(a) <= 0.5 * length:
            return False
        px = d0 * e1[0] + d1 * e1[1] + d2 * e1[2]
        py = d0 * e2[0] + d1 * e2[1] + d2 * e2[2]
        theta = twist * a
        for offset in offsets:
            phi = theta + offset
            s, c = math.sin(phi), math.cos(phi)
            al = px * c + py * s
            if al >= 0.0 and al <= radius and abs(py * c - px * s) <= half:
                return True
        return False

    reach = math.sqrt(radius * radius + half * half)
    ext = [abs(0.5 * length * u[a]) + reach * math.sqrt(max(1.0 - u[a] * u[a], 0.0)) for a in range(3)]
    center = shape["center"]
    return inside, [center[a] - ext[a] for a in range(3)], [center[a] + ext[a] for a in range(3)]


def shape_count(b, r):
    """Particles of a block with a shape: its lattice points that the shape
    keeps (only those in the helix's bounding box are tested)."""
    start, end = b["start"], b["end"]
    n = axis_counts(start, end, r)
    d = 2 * r
    first = [(start[a] + end[a] - max(n[a] - 1, 0) * d) * 0.5 for a in range(3)]
    inside, lo, hi = helix_inside(b["shape"])
    rng = [
        range(
            max(0, math.floor((lo[a] - first[a]) / d) - 1),
            min(n[a], math.ceil((hi[a] - first[a]) / d) + 2),
        )
        for a in range(3)
    ]
    m = 0
    for i in rng[0]:
        x = first[0] + i * d
        for j in rng[1]:
            y = first[1] + j * d
            for k in rng[2]:
                if inside(x, y, first[2] + k * d):
                    m += 1
    if b["shape"].get("keep", "inside") == "inside":
        return m
    return n[0] * n[1] * n[2] - m


def block_count(b, r):
    return shape_count(b, r) if "shape" in b else count(b["start"], b["end"], r)


def counts(scene):
    r = scene["Configuration"]["particleRadius"]
    fluid_ids = {
        m["id"] for m in scene["Materials"] if m.get("PIISPH", {}).get("isFluid", True)
    }
    f = s = 0
    for b in scene["FluidBlocks"]:
        n = block_count(b, r)
        if b["id"] in fluid_ids:
            f += n
        else:
            s += n
    return f, s


def kilo(n):
    return f"{n / 1000:.1f}K"


def configuration(r, stop_at, drag, adhesion=0.0, falloff=0.0, dt=0.001):
    return {
        "particleRadius": r,
        "gravitation": [0, -9.81, 0],
        "timeStepSize": dt,
        "cflMethod": 0,
        "stopAt": stop_at,
        "boundaryHandlingMethod": 0,
        "PIISPH": {
            "minIterations": 2,
            "maxIterations": 100,
            "maxError": 0.05,
            "drag": drag,
            "adhesion": adhesion,
            "adhesionFalloff": falloff,
        },
    }


# Table 1: fluid rho 1000, mu_f 20 Pa s -> nu 0.02 m^2/s (every scene).
FLUID = {
    "id": "fluid",
    "density0": 1000,
    "viscosityMethod": 0,
    "PIISPH": {"viscosity": 0.02},
}


def solid(density0, porosity, youngs_kpa, poisson, fixed=None, explicit_viscosity=False):
    m = {"id": "solid", "density0": density0}
    if explicit_viscosity:
        # As Porous_Seep.json / Porous_Float.json: explicit solid viscosity.
        m["viscosityMethod"] = 1
        m["Standard viscosity"] = {"viscosity": 0.01, "viscosityBoundary": 0.1}
    else:
        m["viscosityMethod"] = 0
    p = {
        "isFluid": False,
        "porosity": porosity,
        "youngsModulus": youngs_kpa * 1000.0,
        "poissonsRatio": poisson,
    }
    if fixed is not None:
        p["fixedBoxMin"], p["fixedBoxMax"] = fixed
    m["PIISPH"] = p
    return m


def container(lo, hi):
    """A box container from its inner corners."""
    return {
        "geometryFile": "UnitBox.obj",
        "translation": [(a + b) / 2 for a, b in zip(lo, hi)],
        "scale": [b - a for a, b in zip(lo, hi)],
        "isWall": True,
        "mapInvert": True,
    }


def block(mid, start, end):
    return {"id": mid, "denseMode": 0, "start": list(start), "end": list(end)}


def scene(description, config, materials, bodies, blocks):
    return {
        "Description": description,
        "Configuration": config,
        "Materials": materials,
        "RigidBodies": bodies,
        "FluidBlocks": blocks,
    }


def emit(name, variants, default, build, r_default, r_paper, table2, paper_note):
    """Write `name/VARIANT.json` for each variant (default resolution),
    `name/default.json` (= the default variant) and `name/paper.json` (the
    default variant at Table 1's radius).  `build(r, params)` returns
    (description, scene without Description)."""
    for v, params in variants.items():
        desc, s = build(r_default, params)
        # Counted as written (numbers rounded to 9 digits).
        s = clean(s)
        f, so = counts(s)
        s["Description"] = f"{desc} [default resolution r = {r_default * 100:g} cm: {f} fluid / {so} solid particles]"
        if v != "default":
            write(f"{name}/{v}.json", reorder(s))
        if v == default:
            d = dict(s)
            if v != "default":
                d["Description"] = f"{desc} [= {name}/{v}; default resolution r = {r_default * 100:g} cm: {f} fluid / {so} solid particles]"
            write(f"{name}/default.json", reorder(d))
            if name in TOP_LEVEL_COPIES:
                # Kept for tests and docs that name the file: `sph run NAME`
                # finds NAME.json before NAME/default.json.
                write(f"{name}.json", reorder(d))
    desc, s = build(r_paper, variants[default])
    s = clean(s)
    f, so = counts(s)
    s["Description"] = (
        f"{desc} [paper resolution r = {r_paper * 100:g} cm: {kilo(f)} fluid / {kilo(so)} solid particles, "
        f"Table 2: {table2}; {paper_note}]"
    )
    write(f"{name}/paper.json", reorder(s))


def reorder(s):
    keys = ["Description", "Configuration", "Materials", "RigidBodies", "FluidBlocks"]
    return {k: s[k] for k in keys}


# ---------------------------------------------------------------- porosity / seepage
# Porous_Seep.json's layout: a 1 x 4 x 1 m tank, a 0.975 m porous cube on the
# floor and a 0.975 m water column on it.  0.975 m is 48 spacings at 1 cm
# (Table 2's 48^3 = 110,592 particles per block) and 23 at 2 cm, and puts the
# first particles 3r from the walls at both radii.  (Solid particles at 2r
# from a wall, which counts as a solid of zero porosity, start compressed.)


def seep_layout(r, drag, adhesion, falloff, solid_material, stop_at):
    return (
        configuration(r, stop_at, drag, adhesion, falloff),
        [FLUID, solid_material],
        [container([-0.5, 0.0, -0.5], [0.5, 4.0, 0.5])],
        [
            block("fluid", [-0.4875, 0.9875, -0.4875], [0.4875, 1.9625, 0.4875]),
            block("solid", [-0.4875, 0.0125, -0.4875], [0.4875, 0.9875, 0.4875]),
        ],
    )


def porosity_build(r, p):
    phi = p["phi"]
    c, m, b, fb = seep_layout(
        r, 5.0, 0.0, 0.0, solid(2000, phi, 250, 0.33, explicit_viscosity=True), 1.5
    )
    desc = (
        f"Porosity, phi {phi}: a 1 m water column on a 1 m porous block (rho_s 2000, E 250 kPa, "
        f"nu 0.33, drag 5 Pa s, C 0) seeps through it, faster with more porosity (Porous_Seep layout)"
    )
    return desc, scene(desc, c, m, b, fb)


def seepage_build(r, p):
    c, m, b, fb = seep_layout(
        r,
        p["drag"],
        p["C"],
        p["eta"],
        solid(2000, 0.5, 500, 0.33, explicit_viscosity=True),
        1.5,
    )
    cap = f"C {p['C']:g} N/m, eta {p['eta']}" if p["C"] else "C 0"
    desc = (
        f"Seepage, drag {p['drag']:g} Pa s, {cap}: a 1 m water column seeps through a 1 m porous block "
        f"(phi 0.5, rho_s 2000, E 500 kPa, nu 0.33; Porous_Seep layout)"
    )
    return desc, scene(desc, c, m, b, fb)


# ---------------------------------------------------------------- capillary / comparison
# Porous_Climb.json's layout: a 3 x 4 x 1 m tank, a 0.96 x 0.975 x 0.96 m
# porous block on the floor, its first layer 3r above it (the reference's
# 0.94 x 0.99 x 0.94 m has half-spacing ties at 2 cm), in the middle
# between two 0.44 m deep pools (lifted by 1 cm so that the first fluid layer
# sits 3r above the floor at the default radius).


def climb_layout(r, drag, adhesion, falloff, solid_material, stop_at):
    return (
        configuration(r, stop_at, drag, adhesion, falloff),
        [FLUID, solid_material],
        [container([-1.5, 0.0, -0.5], [1.5, 4.0, 0.5])],
        [
            block("fluid", [-1.48, 0.02, -0.48], [-0.6, 0.46, 0.48]),
            block("fluid", [0.6, 0.02, -0.48], [1.48, 0.46, 0.48]),
            block("solid", [-0.48, 0.0125, -0.48], [0.48, 0.9875, 0.48]),
        ],
    )


def capillary_build(r, p):
    c, m, b, fb = climb_layout(r, 1.0, p["C"], p["eta"], solid(1000, 0.6, 250, 0.33), 2.0)
    desc = (
        f"Capillary action, C {p['C']:g} N/m, eta {p['eta']}: a porous block (phi 0.6, rho_s 1000, "
        f"E 250 kPa, nu 0.33, drag 1 Pa s) between two pools; water climbs into it, as high and as fast as C "
        f"and eta make it (Porous_Climb layout)"
    )
    return desc, scene(desc, c, m, b, fb)


def ren2021_configuration(c, ren):
    """`c` for the ren2021 mode (docs/ren2021.md): the coupling keys of this
    paper's method removed, the model's own keys in `PIISPH.ren2021`."""
    solver = c["PIISPH"]
    for key in ("drag", "adhesion", "adhesionFalloff"):
        solver.pop(key)
    solver["mode"] = "ren2021"
    solver["ren2021"] = dict(ren)
    return c


# The ren2021 variants' absorption: a permeability of 1e-10 m^2 and the
# default bulk moduli (Biot modulus 1.25 MPa); absorption rates 0.5 (slow)
# and 10 (fast), chosen from runs of the comparison at r = 4 cm (where the
# exchange per step is 4 times smaller than at 2 cm, scenes/README.md) so
# that the two absorb at visibly different rates.
REN_PERMEABILITY = 1e-10
REN_SLOW = 0.5
REN_FAST = 10.0


def comparison_build(r, p):
    c, m, b, fb = climb_layout(r, p["drag"], 1000.0, 1.0, solid(1300, 0.6, 250, 0.33), 2.0)
    if "ren" in p:
        c = ren2021_configuration(c, p["ren"])
        desc = (
            f"Comparison, {p['label']} absorption with the model of Ren et al. 2021 (mode ren2021, "
            f"absorption rate {p['ren']['absorptionRate']:g}, permeability {p['ren']['permeability']:g} m^2): "
            f"rho_s 1300, phi 0.6, E 250 kPa (Porous_Climb layout)"
        )
        return desc, scene(desc, c, m, b, fb)
    desc = (
        f"Comparison (Ren et al. 2021), {p['label']} absorption, drag {p['drag']:g} Pa s: as capillary with "
        f"rho_s 1300, phi 0.6, E 250 kPa, C 1000 N/m, eta 1.0 (Porous_Climb layout)"
    )
    return desc, scene(desc, c, m, b, fb)


# ---------------------------------------------------------------- wall
# A dam break in a 2 x 1.2 x 0.6 m tank: a 0.6 x 0.8 x 0.56 m water column at
# the left wall runs into a 0.2 m thick, 0.6 m tall porous elastic wall that
# spans the tank's depth; its particles below 7.5 cm (three layers at 1 cm,
# one at 2 cm) are fixed, so that it bends instead of sliding.
#
# Porous blocks next to a wall keep their first particles 3r from it at both
# radii, as the reference scenes do: 2r (the lattice spacing) is too close
# for the Akinci boundary, which then compresses them (the resting dam, no
# water, reached 0.5 m/s, 0.09 m/s at 3r; fixed letters never converge).  A tank width W = 0.04k + 0.12 m and
# a block L with L/4cm in [n + 1.25, n + 1.5) (n particles at 2 cm) give that:
# e.g. W 0.6, L 0.575 (28 particles at 1 cm, 13 at 2 cm); a floor-standing
# block of n = 14 at 2 cm spans 0.0125..0.6275 m (30 at 1 cm).


def wall_build(r, p):
    fixed = ([0.15, -0.1, -0.35], [0.45, 0.075, 0.35])
    c = configuration(r, 2.0, p["drag"])
    desc = (
        f"Wall, drag {p['drag']:g} Pa s: a dam break hits a porous elastic wall (0.2 m thick, 0.6 m tall, "
        f"bottom layers fixed; rho_s 3000, phi 0.6, E 750 kPa, nu 0.33, C 0): "
        f"low drag lets the water through, high drag blocks it"
    )
    return desc, scene(
        desc,
        c,
        [FLUID, solid(3000, 0.6, 750, 0.33, fixed=fixed)],
        [container([-1.0, 0.0, -0.3], [1.0, 1.2, 0.3])],
        [
            block("fluid", [-0.98, 0.02, -0.28], [-0.38, 0.82, 0.28]),
            block("solid", [0.2, 0.0125, -0.2875], [0.4, 0.6275, 0.2875]),
        ],
    )


# ---------------------------------------------------------------- dam
# A dam break in a 2 x 1.5 x 0.52 m tank: a 0.6 x 0.96 x 0.48 m water column
# against a 0.44 m thick, 0.6 m tall porous dam spanning the tank's depth
# (3r from the side walls and the floor); its particles below 7.5 cm are fixed.


def dam_build(r, p):
    fixed = ([-0.05, -0.1, -0.3], [0.5, 0.075, 0.3])
    desc = (
        "Dam: a dam break against a porous dam (0.44 m thick, 0.6 m tall, bottom layers fixed; "
        "rho_s 3000, phi 0.4, E 1000 kPa, nu 0.33, drag 5 Pa s, C 0)"
    )
    c = configuration(r, 2.0, 5.0)
    if "ren" in p:
        c = ren2021_configuration(c, p["ren"])
        gravity = " with gravity in the Darcy flow" if p["ren"].get("darcyGravity") else ""
        desc = (
            f"Dam with the model of Ren et al. 2021{gravity} (mode ren2021, absorption rate "
            f"{p['ren']['absorptionRate']:g}, permeability {p['ren']['permeability']:g} m^2): a dam break "
            "against a porous dam (0.44 m thick, 0.6 m tall, bottom layers fixed; rho_s 3000, phi 0.4, "
            "E 1000 kPa, nu 0.33)"
        )
    return desc, scene(
        desc,
        c,
        [FLUID, solid(3000, 0.4, 1000, 0.33, fixed=fixed)],
        [container([-1.0, 0.0, -0.26], [1.0, 1.5, 0.26])],
        [
            block("fluid", [-0.98, 0.02, -0.24], [-0.38, 0.98, 0.24]),
            block("solid", [0.0, 0.0125, -0.2475], [0.44, 0.6275, 0.2475]),
        ],
    )


# ---------------------------------------------------------------- buoyancy
# Porous_Float.json widened to Table 2's counts: a 1.45 x 2 x 1.45 m tank with
# 1.04 m of water; a 0.58 x 0.5 x 0.58 m porous block is dropped from about
# 10 cm above the surface.  No block length is a half-integer number of
# spacings at 1, 2.5, 4 or 5 cm (the radii the tests use).


def buoyancy_build(r, p):
    rho = p["rho"]
    phase = rho / 0.45
    fate = "floats" if phase < 1000 else "sinks"
    desc = (
        f"Buoyancy, {p['label']}: a porous block (phi 0.55, rho_s {rho:g}, solid-phase density {phase:.1f} kg/m3, "
        f"E 750 kPa, nu 0.33, drag 1 Pa s, C 0) dropped into a tank {fate}"
    )
    return desc, scene(
        desc,
        configuration(r, 2.0, 1.0),
        [FLUID, solid(rho, 0.55, 750, 0.33, explicit_viscosity=True)],
        [container([-0.725, 0.0, -0.725], [0.725, 2.0, 0.725])],
        [
            block("fluid", [-0.69, 0.03, -0.69], [0.69, 1.07, 0.69]),
            block("solid", [-0.29, 1.15, -0.29], [0.29, 1.65, 0.29]),
        ],
    )


# ---------------------------------------------------------------- siggraph
# Block letters on a 4 x 5 pixel font (I: 3 wide), pixel 13.5 cm, 45 cm deep,
# 4.5 cm above the floor of a 5.6 x 1.6 x 0.9 m tank (their first layer 3r
# above it at the default radius: fixed particles 2r from a wall start
# compressed and cannot relax, and the pressure solve never converges), all
# fixed; a 5.16 x 0.54 x 0.54 m slab of water above them falls onto them.
#
# Each letter is a few boxes that share faces.  Two abutting blocks would
# leave a gap of two spacings at the seam (each lattice keeps 2r from its
# block's faces), so every box is widened by r on each side: the lattices of
# all boxes then lie on one grid with pixel edges between particles, and the
# boxes' particles tile the letter without gaps or doubles.  The widening
# depends on r, so paper.json and default.json differ in the blocks' extents
# by (r_default - r_paper) = 1.5 cm, not in the letters' shapes; running
# paper.json with --radius shows seams.

FONT = {
    "S": ["####", "#...", "####", "...#", "####"],
    "I": ["###", ".#.", ".#.", ".#.", "###"],
    "G": ["####", "#...", "#.##", "#..#", "####"],
    "R": ["####", "#..#", "####", "#.#.", "#..#"],
    "A": ["####", "#..#", "####", "#..#", "#..#"],
    "P": ["####", "#..#", "####", "#...", "#..."],
    "H": ["#..#", "#..#", "####", "#..#", "#..#"],
}
PIXEL = 0.135
LETTER_BOTTOM = 0.045
LETTER_DEPTH = 0.45
WORD = "SIGGRAPH"


def letter_rects(rows):
    """Pixels as rectangles (col0, col1, row0, row1), rows counted from the
    top: horizontal runs, merged with identical runs of the rows below."""
    runs = []
    for j, row in enumerate(rows):
        i = 0
        while i < len(row):
            if row[i] == "#":
                k = i
                while k < len(row) and row[k] == "#":
                    k += 1
                runs.append([i, k, j, j + 1])
                i = k
            else:
                i += 1
    merged = []
    for run in runs:
        for m in merged:
            if m[0] == run[0] and m[1] == run[1] and m[3] == run[2]:
                m[3] = run[3]
                break
        else:
            merged.append(run)
    return merged


def siggraph_blocks(r):
    widths = [len(FONT[c][0]) for c in WORD]
    total_cols = sum(widths) + len(WORD) - 1
    x0 = -total_cols * PIXEL / 2
    blocks = []
    col = 0
    for ch, w in zip(WORD, widths):
        rows = FONT[ch]
        for c0, c1, j0, j1 in letter_rects(rows):
            nrows = len(rows)
            lo = [
                x0 + (col + c0) * PIXEL - r,
                LETTER_BOTTOM + (nrows - j1) * PIXEL - r,
                -LETTER_DEPTH / 2 - r,
            ]
            hi = [
                x0 + (col + c1) * PIXEL + r,
                LETTER_BOTTOM + (nrows - j0) * PIXEL + r,
                LETTER_DEPTH / 2 + r,
            ]
            blocks.append(block("solid", lo, hi))
        col += w + 1
    return blocks


def siggraph_build(r, p):
    fixed = ([-2.7, -0.1, -0.3], [2.7, 0.75, 0.3])
    desc = (
        "SIGGRAPH: fixed porous block letters (phi 0.75, rho_s 50000, E 10 GPa, nu 0.49, C 2000 N/m, eta 0.7, "
        "drag 0.5 Pa s, all solid particles fixed) soak up water poured over them (dt 0.5 ms)"
    )
    letters = siggraph_blocks(r)
    return desc, scene(
        desc,
        configuration(r, 1.0, 0.5, 2000.0, 0.7, dt=0.0005),
        [FLUID, solid(50000, 0.75, 1e7, 0.49, fixed=fixed)],
        [container([-2.8, 0.0, -0.45], [2.8, 1.6, 0.45])],
        [block("fluid", [-2.58, 0.8, -0.27], [2.58, 1.34, 0.27])] + letters,
    )


# ---------------------------------------------------------------- kinematic bodies


def obstacle(lo, hi, motion=None, axis=None, angle=0.0):
    """An obstacle box from its corners (before any rotation), optionally
    rotated by `angle` radians about `axis` through its centre, optionally
    moving (`motion`: a list of segments, README.md "Scene files")."""
    body = {
        "geometryFile": "UnitBox.obj",
        "translation": [(a + b) / 2 for a, b in zip(lo, hi)],
        "scale": [b - a for a, b in zip(lo, hi)],
        "isWall": False,
        "mapInvert": False,
    }
    if angle:
        body["rotationAxis"] = list(axis)
        body["rotationAngle"] = angle
    if motion:
        body["motion"] = motion
    return body


def translate(velocity, start, end):
    return {"type": "translate", "velocity": list(velocity), "start": start, "end": end}


def lattice(start, end, r):
    """First and last particle coordinates per axis of a block (the
    loader's rule: round((end - start)/2r) - 1 particles, centred)."""
    first, last = [], []
    for a in range(3):
        n = max(math.floor((end[a] - start[a]) / (2 * r) + 0.5) - 1, 0)
        span = (n - 1) * 2 * r
        first.append((start[a] + end[a] - span) / 2)
        last.append((start[a] + end[a] + span) / 2)
    return first, last


def cfl_configuration(r, stop_at, drag, adhesion, falloff):
    """Table 2's sponge and propeller: CFL time step (cflMethod 1),
    Δt = 0.5 · 0.4 · 2r / max|v| between 0.01 ms and 1 ms (the fixed step of
    the other scenes as the cap)."""
    c = configuration(r, stop_at, drag, adhesion, falloff)
    c["cflMethod"] = 1
    c["cflFactor"] = 0.5
    c["cflMinTimeStepSize"] = 1e-5
    c["cflMaxTimeStepSize"] = 1e-3
    return c


# ---------------------------------------------------------------- sponge
# A porous sponge (0.99 x 0.69 x 0.93 m: 32 x 22 x 30 particles at 1.5 cm;
# phi 0.6, rho_s 1000, E 250 kPa, nu 0.49, C 1000, eta 0.7, drag 0.5;
# Table 1) lies on a shelf in the middle of a 2.3 x 2.4 x 1.7 m tank.  A
# block of viscous water (mu_f 50 Pa s: nu 0.05 m^2/s) about the sponge's
# pore volume falls onto it and soaks in; what runs off falls into the pool
# on the floor (the rest of Table 2's 61.5K fluid particles).  Then two
# vertical plates left and right of the sponge move in (0.28 m each at
# 0.4 m/s), hold, and move back out.  The sponge's pores may collapse
# (isCompressible, supplement Eq. 20): were the porous object incompressible
# (Eq. 22), no squeeze could press water out.  The shelf and the plates
# leave 25 cm to the tank's front and back walls: the water runs off there.
#
# With Table 1's nu 0.49 the skeleton is nearly incompressible (lambda =
# 4.1 MPa against mu = 84 kPa, docs/model.md §3): squeezed, the sponge spreads
# up and sideways more than it compresses and gives up less water.
# The reference code drops lambda from the volume term (docs/model.md §3, known
# discrepancy), so the paper's sponge had mu = 84 kPa and no lambda; the
# variant `lambda0` has exactly that (E = 2 mu = 167.8 kPa, nu 0) and gives
# its water up when squeezed (scenes/README.md has the numbers).

SPONGE_RADII = (0.015, 0.025)  # paper, default
SPONGE_SIZE = [0.99, 0.69, 0.93]
SHELF_TOP = 0.7
PLATE_GAP = 0.08  # from the sponge block's faces to the plates' at t = 0
SQUEEZE = {"start": 1.0, "travel": 0.28, "speed": 0.4, "hold": 0.5}


def clearance_offset(length, radii, gap=3.0):
    """How far above a floor a block of `length` must start so that its
    first particle is `gap` r above it at every radius in `radii`."""
    need = 0.0
    for r in radii:
        d = 2 * r
        k = max(math.floor(length / d + 0.5) - 1, 0)
        slack = (length - (k - 1) * d) / 2
        need = max(need, gap * r - slack)
    return need


def sponge_build(r, p):
    sq = SQUEEZE
    t_in = sq["travel"] / sq["speed"]
    t0 = sq["start"]
    t1 = t0 + t_in
    t2 = t1 + sq["hold"]
    t3 = t2 + t_in
    stop_at = round(t3 + 0.5, 6)
    sx, sy, sz = SPONGE_SIZE
    y0 = SHELF_TOP + clearance_offset(sy, SPONGE_RADII)
    lo = [-sx / 2, y0, -sz / 2]
    hi = [sx / 2, y0 + sy, sz / 2]
    px = sx / 2 + PLATE_GAP
    plate_y = [SHELF_TOP + 0.01, hi[1] + 0.1]
    depth = [-0.6, 0.6]
    v = sq["speed"]
    bodies = [
        container([-1.15, 0.0, -0.85], [1.15, 2.4, 0.85]),
        # The shelf: 1.6 x 0.06 x 1.2 m, its top at 0.7 m.
        obstacle([-0.8, SHELF_TOP - 0.06, depth[0]], [0.8, SHELF_TOP, depth[1]]),
        # The plates, 4 cm thick: in, hold, out.
        obstacle(
            [-px - 0.04, plate_y[0], depth[0]],
            [-px, plate_y[1], depth[1]],
            [translate([v, 0, 0], t0, t1), translate([-v, 0, 0], t2, t3)],
        ),
        obstacle(
            [px, plate_y[0], depth[0]],
            [px + 0.04, plate_y[1], depth[1]],
            [translate([-v, 0, 0], t0, t1), translate([v, 0, 0], t2, t3)],
        ),
    ]
    # Poured onto the sponge: 0.84 x 0.54 x 0.84 m (its pore volume), its
    # first particles 3r or more above the sponge's last.
    pour_y = hi[1] + max(0.02, clearance_offset(0.54, SPONGE_RADII, 4.0))
    water = [
        block("fluid", [-0.42, pour_y, -0.42], [0.42, pour_y + 0.54, 0.42]),
        # The pool on the floor, below the shelf.
        block("fluid", [-1.13, 0.025, -0.83], [1.13, 0.425, 0.83]),
    ]
    fluid = dict(FLUID, PIISPH={"viscosity": 0.05})
    sponge = solid(1000, 0.6, p["E"], p["nu"])
    sponge["PIISPH"]["isCompressible"] = True
    desc = (
        f"Sponge{p['label']}: viscous water (mu_f 50 Pa s) poured onto a porous sponge (phi 0.6, rho_s 1000, "
        f"E {p['E']:g} kPa, nu {p['nu']:g}, compressible pores, C 1000 N/m, eta 0.7, drag 0.5 Pa s) on a shelf "
        f"soaks in; two kinematic plates squeeze it from {t0:g} s to {t1:g} s, hold, and let go from {t2:g} s "
        f"to {t3:g} s; what water runs out drips into the pool; CFL time step"
    )
    return desc, scene(
        desc,
        cfl_configuration(r, stop_at, 0.5, 1000.0, 0.7),
        [fluid, sponge],
        bodies,
        water + [block("solid", lo, hi)],
    )


# ---------------------------------------------------------------- propeller
# Light porous objects (four 0.335 m cubes, 16^3 particles each at 1 cm;
# rho_s 150, phi 0.55: solid-phase density 333 kg/m^3, they float; E 750 kPa,
# nu 0.33, C 75, eta 0.8, drag 1; Table 1) are dropped into a 2.9 x 0.88 x
# 2.9 m pool in a 2.94 x 1.8 x 2.94 m tank (its particles 3r from the walls
# at 3.5 cm, 4r at 1 cm: the tank is 42 spacings wide at 3.5 cm).  A propeller on a vertical shaft
# (a square hub and four blades 0.65 m long, 0.2 m chord, pitched 25°,
# built from rotated boxes that share one motion) is lowered from above
# into the surface (0.25 m at 0.5 m/s), spins up in three steps to one
# turn per second (tip speed 4.4 m/s; at 1 cm the blade tips set the CFL
# step, 0.9 ms) and stirs the pool: the objects are
# hit by the blades and carried around by the swirl.  The objects stand
# between the blades at t = 0 and reach into their sweep.

PROPELLER_RADII = (0.01, 0.035)  # paper, default
PROP = {
    "hub": 0.08,          # square shaft, m
    "inner": 0.05,        # blade root radius
    "outer": 0.7,         # blade tip radius
    "chord": 0.2,
    "thickness": 0.04,
    "pitch": math.radians(25.0),
    "blades": 4,
    "omega": 2 * math.pi, # rad/s at full speed
    "lower": (0.25, 0.5), # lowered by 0.25 m at 0.5 m/s from t = 0
    "spin_steps": (0.3, 0.3),  # at 1/3 and 2/3 of omega for 0.3 s each
}
OBJECT_SIZE = 0.335
OBJECT_RADIUS = 0.85  # distance of the objects' centres from the shaft


def quat_mul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def quat_axis_angle(axis, angle):
    n = math.sqrt(sum(a * a for a in axis))
    s = math.sin(angle / 2) / n
    return (math.cos(angle / 2), axis[0] * s, axis[1] * s, axis[2] * s)


def quat_to_axis_angle(q):
    w, x, y, z = q
    if w < 0:
        w, x, y, z = -w, -x, -y, -z
    angle = 2 * math.acos(min(1.0, w))
    s = math.sqrt(max(0.0, 1 - w * w))
    if s < 1e-12:
        return [1.0, 0.0, 0.0], 0.0
    return [x / s, y / s, z / s], angle


def propeller_bodies(center_y):
    """Hub and blades around the vertical axis through (0, ., 0), blade
    centres at height `center_y`, each blade a box along x pitched about x,
    then turned about y to its place; all move together."""
    p = PROP
    t = 0.0
    depth, speed = p["lower"]
    motion = [translate([0, -speed, 0], t, depth / speed)]
    t = depth / speed
    for k, dur in enumerate(p["spin_steps"]):
        omega = p["omega"] * (k + 1) / (len(p["spin_steps"]) + 1)
        motion.append(
            {"type": "rotate", "axis": [0, 1, 0], "center": [0, 0, 0], "angularVelocity": omega,
             "start": t, "end": t + dur}
        )
        t += dur
    motion.append(
        {"type": "rotate", "axis": [0, 1, 0], "center": [0, 0, 0], "angularVelocity": p["omega"],
         "start": t}
    )
    hub = p["hub"] / 2
    bodies = [obstacle([-hub, center_y - 0.1, -hub], [hub, center_y + 0.45, hub], motion)]
    length = p["outer"] - p["inner"]
    mid = (p["outer"] + p["inner"]) / 2
    half = [length / 2, p["thickness"] / 2, p["chord"] / 2]
    pitch = quat_axis_angle([1, 0, 0], p["pitch"])
    for k in range(p["blades"]):
        theta = 2 * math.pi * k / p["blades"]
        q = quat_mul(quat_axis_angle([0, 1, 0], theta), pitch)
        axis, angle = quat_to_axis_angle(q)
        # Centre turned about y by theta: (mid cos, ., -mid sin).
        c = [mid * math.cos(theta), center_y, -mid * math.sin(theta)]
        lo = [c[i] - half[i] for i in range(3)]
        hi = [c[i] + half[i] for i in range(3)]
        bodies.append(obstacle(lo, hi, motion, axis=axis, angle=angle))
    return bodies, t


def propeller_build(r, p):
    radii = PROPELLER_RADII
    # The pool: 2.9 x 0.88 x 2.9 m, 3r or more from the walls and floor.
    ly = 0.88
    y0 = clearance_offset(ly, radii)
    pool = block("fluid", [-1.45, y0, -1.45], [1.45, y0 + ly, 1.45])
    surface = max(lattice(pool["start"], pool["end"], rr)[1][1] for rr in radii)
    # Objects dropped from 3r or more above the surface's last particles.
    oy = surface + clearance_offset(OBJECT_SIZE, radii, 0.0) + 3.0 * max(radii)
    h = OBJECT_SIZE / 2
    objects = []
    for k in range(4):
        a = math.pi / 4 + k * math.pi / 2
        cx, cz = OBJECT_RADIUS * math.cos(a), OBJECT_RADIUS * math.sin(a)
        objects.append(block("solid", [cx - h, oy, cz - h], [cx + h, oy + OBJECT_SIZE, cz + h]))
    # The blades start 0.2 m above the surface and are lowered 0.25 m.
    props, spun_up = propeller_bodies(surface + 0.2)
    c = cfl_configuration(r, 3.0, 1.0, 75.0, 0.8)
    desc = (
        "Propeller: four light porous cubes (rho_s 150, phi 0.55, E 750 kPa, nu 0.33, C 75 N/m, eta 0.8, "
        "drag 1 Pa s; they float) dropped into a pool are pushed around by a kinematic propeller "
        f"(four pitched blades, 0.7 m radius) lowered into the surface and spun up by {spun_up:g} s to "
        f"{PROP['omega']:.3g} rad/s (tip speed {PROP['omega'] * PROP['outer']:.2g} m/s); CFL time step"
    )
    return desc, scene(
        desc,
        c,
        [FLUID, solid(150, 0.55, 750, 0.33)],
        [container([-1.47, 0.0, -1.47], [1.47, 1.8, 1.47])] + props,
        [pool] + objects,
    )


# ---------------------------------------------------------------- fusilli
# A three-blade twisted pasta 2.05 m long (radius 0.33 m, blades 0.14 m
# thick, 1.5 turns; 0.2667 m^3, Table 2's 78.7K particles at 0.75 cm) lying
# along x, its lowest corner 8.3 cm above the floor of a 2.805 x 1.8 x 1.43 m
# tank (first solid layer 3.3r above it at the default radius), under 1.24 m
# of water.  Both blocks carry a helix shape: the solid block, a box around
# the pasta, keeps its lattice points inside the helix; the water block
# fills the tank and keeps those outside the helix grown by 13 cm, so that
# no fluid particle starts within 3r of a solid one at the default radius
# (3.03r).  The hollow is wider than 3r across the blades because their
# faces are steep near the rim (56 degrees from the cross-section at 0.33 m),
# so an in-plane gap of g is a gap of only 0.55 g there.  The tank is 51 x 26
# default spacings wide (the water 3r from the walls; 5.7r at 0.75 cm).  The
# water closes the hollow in the first 0.15 s, then the pasta soaks; stopAt
# 0.4 s (E 100 MPa makes the non-pressure solve take ~70 CG iterations per
# step, ~1 s per step at the default radius on 2 cores).

FUSILLI = {
    "type": "helix",
    "center": [0.0, 0.42, 0.0],
    "axis": [1.0, 0.0, 0.0],
    "length": 2.05,
    "radius": 0.33,
    "thickness": 0.14,
    "turns": 1.5,
    "blades": 3,
}
FUSILLI_GAP = 0.13


def grown(shape, by):
    """The helix grown by `by` across and at the ends, same twist per length."""
    g = dict(shape)
    g["length"] = shape["length"] + 2 * by
    g["radius"] = shape["radius"] + by
    g["thickness"] = shape["thickness"] + 2 * by
    g["turns"] = shape["turns"] * g["length"] / shape["length"]
    return g


def fusilli_build(r, p):
    rd = 0.0275  # the default radius: the tank is a whole number of its spacings
    x, z = 51 * rd, 26 * rd
    hollow = dict(grown(FUSILLI, FUSILLI_GAP), keep="outside")
    water = block("fluid", [-x + rd, rd, -z + rd], [x - rd, rd + 22 * 2 * rd, z - rd])
    water["shape"] = hollow
    pasta = block("solid", [-1.1, 0.025, -0.42], [1.1, 0.925, 0.42])
    pasta["shape"] = dict(FUSILLI, keep="inside")
    desc = (
        "Fusilli: a twisted three-blade pasta (2.05 m long, radius 0.33 m, blades 0.14 m thick, 1.5 turns; "
        "phi 0.8, rho_s 1500, E 100 MPa, nu 0.4, C 2400 N/m, eta 0.88, drag 1 Pa s) lies near the floor of a "
        "tank under 1.24 m of water, which starts 13 cm from it (a hollow of its shape), closes in and soaks it"
    )
    return desc, scene(
        desc,
        configuration(r, 0.4, 1.0, 2400.0, 0.88),
        [FLUID, solid(1500, 0.8, 1e5, 0.4)],
        [container([-x, 0.0, -z], [x, 1.8, z])],
        [water, pasta],
    )


# ---------------------------------------------------------------- the catalogue


def main():
    same_keys = "the variants change the same keys"
    emit(
        "porosity",
        {f"phi{phi}": {"phi": phi} for phi in (0.4, 0.6, 0.8)},
        "phi0.6",
        porosity_build,
        0.02,
        0.01,
        "110.6K / 110.6K",
        f"phi 0.6; {same_keys} (Materials[1].PIISPH.porosity 0.4, 0.8)",
    )
    emit(
        "capillary",
        {
            "c0-eta0": {"C": 0.0, "eta": 0.0},
            "c2500-eta0.7": {"C": 2500.0, "eta": 0.7},
            "c500-eta1.0": {"C": 500.0, "eta": 1.0},
            "c500-eta0.5": {"C": 500.0, "eta": 0.5},
        },
        "c500-eta0.5",
        capillary_build,
        0.02,
        0.01,
        "84.9K / 104.7K",
        f"C 500, eta 0.5; {same_keys} (Configuration.PIISPH.adhesion, adhesionFalloff)",
    )
    emit(
        "wall",
        {f"drag{d:g}": {"drag": d} for d in (0.5, 5.0, 50.0)},
        "drag5",
        wall_build,
        0.02,
        0.01,
        "no counts given",
        f"drag 5; {same_keys} (Configuration.PIISPH.drag 0.5, 50)",
    )
    emit(
        "comparison",
        {
            "slow": {"drag": 5.0, "label": "slow"},
            "fast": {"drag": 0.5, "label": "fast"},
            "ren-slow": {
                "drag": 5.0,
                "label": "slow",
                "ren": {"absorptionRate": REN_SLOW, "permeability": REN_PERMEABILITY},
            },
            "ren-fast": {
                "drag": 0.5,
                "label": "fast",
                "ren": {"absorptionRate": REN_FAST, "permeability": REN_PERMEABILITY},
            },
        },
        "slow",
        comparison_build,
        0.02,
        0.01,
        "84.9K / 104.0K",
        f"slow; {same_keys} (Configuration.PIISPH.drag 0.5 for fast)",
    )
    emit(
        "dam",
        {
            "default": {},
            "ren": {"ren": {"absorptionRate": REN_FAST, "permeability": REN_PERMEABILITY}},
            "ren-gravity": {
                "ren": {
                    "absorptionRate": REN_FAST,
                    "permeability": REN_PERMEABILITY,
                    "darcyGravity": True,
                }
            },
        },
        "default",
        dam_build,
        0.02,
        0.01,
        "32.0K / 15.5K",
        "our method only",
    )
    emit(
        "buoyancy",
        {
            "light": {"rho": 400.0, "label": "light"},
            "medium": {"rho": 514.3, "label": "medium"},
            "heavy": {"rho": 700.0, "label": "heavy"},
        },
        "light",
        buoyancy_build,
        0.025,
        0.01,
        "242.0K / 18.4K",
        f"light; {same_keys} (Materials[1].density0 514.3, 700)",
    )
    emit(
        "seepage",
        {
            "drag10": {"drag": 10.0, "C": 0.0, "eta": 0.0},
            "drag50": {"drag": 50.0, "C": 0.0, "eta": 0.0},
            "c2500": {"drag": 10.0, "C": 2500.0, "eta": 0.7},
        },
        "drag10",
        seepage_build,
        0.02,
        0.01,
        "110.6K / 110.6K",
        f"drag 10; {same_keys} (Configuration.PIISPH.drag 50; adhesion 2500, adhesionFalloff 0.7)",
    )
    emit(
        "sponge",
        {
            "nu0.49": {"E": 250.0, "nu": 0.49, "label": ""},
            "lambda0": {"E": 250.0 / 1.49, "nu": 0.0, "label": " (the reference code's elasticity: no lambda)"},
        },
        "nu0.49",
        sponge_build,
        SPONGE_RADII[1],
        SPONGE_RADII[0],
        "61.5K / 21.3K",
        "nu 0.49; lambda0 changes Materials[1].PIISPH.youngsModulus to 167785.2 and poissonsRatio to 0",
    )
    emit(
        "propeller",
        {"default": {}},
        "default",
        propeller_build,
        PROPELLER_RADII[1],
        PROPELLER_RADII[0],
        "875.0K / 16.5K",
        "the objects at 1 cm are 16^3 particles, at the default radius 4^3",
    )
    emit(
        "siggraph",
        {"default": {}},
        "default",
        siggraph_build,
        0.0225,
        0.0075,
        "425.3K / 240.4K",
        "the letters' blocks are widened by r (see scenes/README.md)",
    )
    emit(
        "fusilli",
        {"default": {}},
        "default",
        fusilli_build,
        0.0275,
        0.0075,
        "1000.0K / 78.7K",
        "the blocks are helix shapes (scenes/README.md)",
    )


if __name__ == "__main__":
    main()
