"""The `porous_sph` package: loading, stepping, the fields as numpy views,
the summary, and the errors `sph run` reports.

Scenes run coarse (r = 4 cm: 1100 fluid, 1331 solid particles for
`capillary`) so that the whole file takes a few seconds on two cores.
`SPH_BIN`, where set, is the `sph` binary whose messages and summary keys
the package must match.
"""

import gc
import json
import os
import subprocess
import threading

import numpy as np
import pytest

import porous_sph

RADIUS = 0.04
# Fluid rows are re-sorted every 25 steps (SimulationOptions::reorder_every).
PAST_A_REORDER = 30
FIELDS_VIEWED = ["positions", "velocities", "masses", "ids", "saturation", "porosity"]
FIELDS_COPIED = ["densities", "pressures"]


def capillary():
    return porous_sph.Simulation("capillary", radius=RADIUS, threads=2)


def sph_bin():
    path = os.environ.get("SPH_BIN")
    if not path:
        pytest.skip("SPH_BIN is not set")
    return path


def cli_error(*args):
    """The `error: ...` line of `sph run ARGS`, without the prefix."""
    done = subprocess.run(
        [sph_bin(), "run", *args, "--steps", "1", "--format", "none", "-q"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2, done.stderr
    line = done.stderr.strip().splitlines()[-1]
    assert line.startswith("error: "), line
    return line[len("error: "):]


def test_a_built_in_scene_loads_with_its_overrides():
    sim = capillary()
    assert sim.name == "capillary"
    assert sim.scene_file == os.path.join(porous_sph.scenes_dir(), "capillary.json")
    assert sim.particle_radius == RADIUS
    assert sim.mode == "coupled"
    assert sim.threads == 2
    assert (sim.n_fluid, sim.n_solid) == (1100, 1331)
    assert sim.n_boundary > 0
    assert (sim.time, sim.steps) == (0.0, 0)
    split = porous_sph.Simulation("capillary", radius=RADIUS, mode="split", threads=1)
    assert split.mode == "split"
    assert split.threads == 1
    assert "capillary" in [name for name, _ in porous_sph.scenes()]


def test_fields_have_one_row_per_dynamic_particle():
    sim = capillary()
    sim.step()
    n = sim.n_fluid + sim.n_solid
    shapes = {
        "positions": ((n, 3), np.float64),
        "velocities": ((n, 3), np.float64),
        "masses": ((n,), np.float64),
        "ids": ((n,), np.uint32),
        "saturation": ((n,), np.float64),
        "porosity": ((n,), np.float64),
        "densities": ((n,), np.float64),
        "pressures": ((n,), np.float64),
    }
    for name, (shape, dtype) in shapes.items():
        array = getattr(sim, name)
        assert array.shape == shape, name
        assert array.dtype == dtype, name
        assert np.isfinite(array).all(), name
    assert sorted(sim.ids) == list(range(n))


def test_fields_are_read_only_views_of_one_buffer():
    sim = capillary()
    for name in FIELDS_VIEWED:
        first, second = getattr(sim, name), getattr(sim, name)
        assert not first.flags.owndata, name
        assert not first.flags.writeable, name
        assert type(first.base).__name__ == "FieldBuffer", name
        assert first.__array_interface__["data"][0] == second.__array_interface__["data"][0], name
        with pytest.raises(ValueError):
            first[0] = 1
        with pytest.raises(ValueError):
            first.setflags(write=True)
    for name in FIELDS_COPIED:
        array = getattr(sim, name)
        assert array.flags.writeable, name
        assert not np.shares_memory(array, getattr(sim, name)), name


def test_a_view_keeps_its_state_while_the_simulation_steps_on():
    sim = capillary()
    held = sim.positions
    held_ids = sim.ids
    before, ids_before = held.copy(), held_ids.copy()
    sim.run(steps=PAST_A_REORDER)
    assert (sim.ids != ids_before).any(), "the fluid rows were re-sorted"
    # The held views still show the state they were fetched at, through
    # the re-sort of the fluid rows...
    np.testing.assert_array_equal(held, before)
    np.testing.assert_array_equal(held_ids, ids_before)
    # ...and a fresh fetch shows the state after the steps: particle for
    # particle (matched by id), the fluid has moved.
    after = sim.positions
    assert not np.shares_memory(after, held)
    by_id_after = np.empty_like(after)
    by_id_after[sim.ids] = after
    by_id_before = np.empty_like(before)
    by_id_before[ids_before] = before
    fluid = ids_before[: sim.n_fluid]
    assert np.linalg.norm(by_id_after[fluid] - by_id_before[fluid], axis=1).max() > 1e-6


def test_a_view_keeps_its_simulation_alive():
    def positions_only():
        sim = capillary()
        sim.step()
        return sim.positions, sim.positions.copy(), sim.n_fluid + sim.n_solid

    view, copy, n = positions_only()
    gc.collect()
    assert view.shape == (n, 3)
    np.testing.assert_array_equal(view, copy)


def test_stepping_advances_time_and_keeps_particles_and_mass():
    sim = capillary()
    n_fluid, n_solid = sim.n_fluid, sim.n_solid
    mass = sim.masses.sum()
    sim.step()
    assert sim.steps == 1
    assert sim.dt > 0
    assert sim.time == pytest.approx(sim.dt, rel=1e-12)
    t, dt = sim.time, sim.next_dt
    sim.step()
    assert sim.steps == 2
    assert sim.time == pytest.approx(t + dt, rel=1e-12)
    sim.run(until=0.01)
    assert 0.01 * (1 - 1e-9) <= sim.time < 0.01 + sim.dt
    assert (sim.n_fluid, sim.n_solid) == (n_fluid, n_solid)
    assert sim.masses.sum() == pytest.approx(mass, rel=1e-12)
    # Fluid densities near the rest density of water.
    rho_fluid = sim.densities[: sim.n_fluid]
    assert np.median(rho_fluid) == pytest.approx(1000.0, rel=0.05)
    saturation = sim.saturation[sim.n_fluid :]
    assert ((saturation >= 0) & (saturation <= 1)).all()
    assert np.isfinite(sim.pressures).all()


def test_a_scene_without_porous_coupling_has_no_porous_fields():
    sim = porous_sph.Simulation("dam_break", radius=RADIUS, threads=1)
    sim.step()
    assert sim.n_solid == 0
    assert sim.saturation is None
    assert sim.porosity is None
    assert sim.positions.shape == (sim.n_fluid, 3)


SUMMARY_KEYS = {
    "scene", "scene_file", "description", "mode", "particle_radius", "threads",
    "fluid_particles", "solid_particles", "boundary_particles", "steps", "sim_time",
    "end_time", "dt_avg_ms", "step_ms", "neighbor_ms", "density_ms", "nonpressure_ms",
    "nonpressure_iterations", "pressure_ms", "pressure_iterations", "integration_ms",
    "max_cg_iterations", "max_pressure_iterations", "cg_max_iterations_hit",
    "pressure_max_iterations_hit", "nonpressure_residual_max", "density_error_avg_percent",
    "density_error_max_percent", "over_pressure_avg_percent",
    "density_error_avg_percent_run_max", "max_speed", "kinetic_energy", "finite", "error",
    "fluid_mass", "solid_mass", "particles_outside_domain", "ejected_particles",
    "saturation_avg", "fluid_in_solid", "frames", "surface_frames", "surface_ms_per_frame",
    "wall_s", "warnings",
}  # fmt: skip


def test_the_summary_is_a_dict_of_the_run():
    sim = capillary()
    sim.run(until=0.003)
    summary = sim.summary()
    assert set(summary) == SUMMARY_KEYS
    assert summary["scene"] == "capillary"
    assert summary["steps"] == sim.steps == 3
    assert summary["sim_time"] == sim.time
    assert summary["end_time"] == 0.003
    assert summary["fluid_particles"] == sim.n_fluid
    assert summary["solid_particles"] == sim.n_solid
    assert summary["threads"] == 2
    assert summary["finite"] is True
    assert summary["error"] is None
    assert summary["fluid_mass"] == pytest.approx(sim.masses[: sim.n_fluid].sum())


def test_the_summary_has_the_keys_of_sph_run(tmp_path):
    path = tmp_path / "summary.json"
    subprocess.run(
        [sph_bin(), "run", "capillary", "--radius", str(RADIUS), "--steps", "1",
         "--format", "none", "-q", "--summary", str(path)],
        check=True,
        timeout=120,
    )  # fmt: skip
    assert set(json.loads(path.read_text())) == SUMMARY_KEYS


def test_a_missing_scene_file_raises_the_cli_message(tmp_path):
    missing = str(tmp_path / "missing.json")
    with pytest.raises(porous_sph.SceneError) as raised:
        porous_sph.Simulation(missing)
    assert str(raised.value) == (
        f"scene `{missing}` not found: no such file, and no built-in scene of that name "
        f"in {porous_sph.scenes_dir()} (see `sph scenes`)"
    )
    assert isinstance(raised.value, ValueError)
    with pytest.raises(porous_sph.SceneError, match="scene `no_such_scene` not found"):
        porous_sph.Simulation("no_such_scene")


def test_a_bad_value_in_a_scene_file_raises_the_cli_message(tmp_path):
    scene = tmp_path / "bad.json"
    scene.write_text(json.dumps({"Configuration": {"particleRadius": "abc"}}))
    with pytest.raises(porous_sph.SceneError) as raised:
        porous_sph.Simulation(str(scene))
    assert str(raised.value) == (
        f"{scene}: Configuration.particleRadius = \"abc\": expected a number, found a string"
    )


@pytest.mark.parametrize("kind", ["missing", "bad value", "bad key"])
def test_scene_errors_match_sph_run(tmp_path, kind):
    scene = tmp_path / "scene.json"
    if kind == "bad value":
        scene.write_text(json.dumps({"Configuration": {"timeStepSize": -1}}))
    elif kind == "bad key":
        scene.write_text("{\"Configuration\": {\"particleRadius\": 0.1,}")
    expected = cli_error(str(scene))
    with pytest.raises(porous_sph.SceneError) as raised:
        porous_sph.Simulation(str(scene))
    assert str(raised.value) == expected


def test_bad_options_raise_scene_errors():
    with pytest.raises(porous_sph.SceneError, match="not one of coupled, split, ren2021"):
        porous_sph.Simulation("capillary", radius=RADIUS, mode="implicit")
    with pytest.raises(porous_sph.SceneError, match="positive"):
        porous_sph.Simulation("capillary", radius=-0.1)
    with pytest.raises(porous_sph.SceneError, match="at least 1"):
        porous_sph.Simulation("capillary", radius=RADIUS, threads=0)
    sim = capillary()
    with pytest.raises(porous_sph.SceneError, match="one of until"):
        sim.run()
    with pytest.raises(porous_sph.SceneError, match="one of until"):
        sim.run(until=1.0, steps=3)
    assert sim.steps == 0


def test_a_simulation_is_not_read_while_it_steps():
    sim = capillary()
    running = threading.Event()
    errors = []

    def reader():
        running.wait()
        while running.is_set() and not errors:
            try:
                sim.positions
            except RuntimeError as e:
                errors.append(str(e))

    thread = threading.Thread(target=reader)
    thread.start()
    running.set()
    sim.run(steps=40)
    running.clear()
    thread.join()
    assert errors and "borrowed" in errors[0], errors
