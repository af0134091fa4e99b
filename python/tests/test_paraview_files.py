"""The files `sph run` writes for ParaView, read by an independent reader.

Runs the `sph` binary (env `SPH_BIN`, default `target/release/sph`) on the
`dam` scene at a coarse radius for 0.2 s with `--surface`, then reads every
VTK frame and surface mesh with meshio and `series.pvd` with Python's xml
module, and checks them against the run's summary and the scene.

Needs: meshio, numpy, pytest.
"""

import json
import os
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import meshio
import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
SPH_BIN = Path(os.environ.get("SPH_BIN", REPO / "target" / "release" / "sph"))

RADIUS = 0.03
UNTIL = 0.2
FRAME_INTERVAL = 1.0 / 25.0
REST_DENSITY = 1000.0
FIELDS = {"id", "velocity", "density", "pressure", "saturation", "porosity", "phase", "time"}


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    if not SPH_BIN.is_file():
        pytest.fail(f"no sph binary at {SPH_BIN} (set SPH_BIN)")
    out = tmp_path_factory.mktemp("dam")
    summary = out / "summary.json"
    subprocess.run(
        [
            str(SPH_BIN), "run", "dam",
            "--radius", str(RADIUS), "--until", str(UNTIL),
            "--surface", "--threads", "2",
            "--out", str(out), "--summary", str(summary), "-q",
        ],
        check=True,
        timeout=120,
    )
    return out, json.loads(summary.read_text())


def series(path):
    """`(time, file)` of every data set of a ParaView collection."""
    root = ET.parse(path).getroot()
    assert root.tag == "VTKFile" and root.get("type") == "Collection"
    sets = root.find("Collection").findall("DataSet")
    return [(float(d.get("timestep")), d.get("file")) for d in sets]


def frames(run):
    out, _ = run
    return series(out / "series.pvd")


def test_series_lists_the_frames_at_the_frame_interval(run):
    out, summary = run
    listed = frames(run)
    assert len(listed) == summary["frames"]
    assert len(listed) == round(UNTIL / FRAME_INTERVAL) + 1
    times = np.array([t for t, _ in listed])
    assert times[0] == 0.0
    np.testing.assert_allclose(np.diff(times), FRAME_INTERVAL, atol=1.5e-3)
    assert abs(times[-1] - summary["sim_time"]) < 1e-9
    for k, (_, name) in enumerate(listed):
        assert name == f"frame_{k:05d}.vtk"
        assert (out / name).is_file()


def test_frames_hold_the_particles_and_their_fields(run):
    out, summary = run
    boundary = meshio.read(out / "boundary.vtk")
    lo = boundary.points.min(axis=0) - RADIUS
    hi = boundary.points.max(axis=0) + RADIUS
    n_fluid, n_solid = summary["fluid_particles"], summary["solid_particles"]
    assert len(boundary.points) == summary["boundary_particles"]
    assert set(boundary.point_data["phase"].ravel()) == {2}
    for t, name in frames(run):
        frame = meshio.read(out / name)
        assert len(frame.points) == n_fluid + n_solid
        assert FIELDS <= set(frame.point_data), sorted(frame.point_data)
        phase = frame.point_data["phase"].ravel()
        assert (phase[:n_fluid] == 0).all() and (phase[n_fluid:] == 1).all()
        ids = frame.point_data["id"].ravel()
        assert len(set(ids[:n_fluid])) == n_fluid
        # The frame's own time is the one series.pvd gives it.
        np.testing.assert_allclose(frame.point_data["time"].ravel(), t, rtol=1e-12, atol=1e-12)
        assert np.isfinite(frame.points).all()
        assert (frame.points >= lo).all() and (frame.points <= hi).all(), name
        density = frame.point_data["density"].ravel()[:n_fluid]
        # Incompressible inside up to the solver's tolerance; lower only
        # near the free surface, where the kernel's support is part empty.
        assert abs(np.percentile(density, 90) - REST_DENSITY) < 0.01 * REST_DENSITY, name
        assert density.max() < 1.05 * REST_DENSITY, name
        assert density.min() > 0.5 * REST_DENSITY, name
        velocity = frame.point_data["velocity"]
        assert velocity.shape == (n_fluid + n_solid, 3)
        assert np.isfinite(velocity).all()
        saturation = frame.point_data["saturation"].ravel()[n_fluid:]
        assert ((saturation >= 0) & (saturation <= 1)).all()
        porosity = frame.point_data["porosity"].ravel()[:n_fluid]
        assert ((porosity > 0) & (porosity <= 1)).all()


def mesh_triangles(mesh):
    cells = [c.data for c in mesh.cells if c.type == "triangle"]
    others = [c.type for c in mesh.cells if c.type != "triangle"]
    assert not others, others
    return np.concatenate(cells) if cells else np.zeros((0, 3), dtype=int)


def closed_share(triangles):
    """The share of the mesh's edges that exactly two triangles share."""
    edges = np.sort(
        np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]),
        axis=1,
    )
    _, counts = np.unique(edges, axis=0, return_counts=True)
    return (counts == 2).mean()


def nearest_distance(points, particles):
    """Distance from each point to the nearest particle."""
    best = np.full(len(points), np.inf)
    for chunk in np.array_split(np.arange(len(points)), max(1, len(points) // 2000)):
        d2 = ((points[chunk, None, :] - particles[None, :, :]) ** 2).sum(axis=2)
        best[chunk] = d2.min(axis=1)
    return np.sqrt(best)


def test_surfaces_wrap_the_fluid(run):
    out, summary = run
    listed = frames(run)
    surfaces = series(out / "surface.pvd")
    assert [t for t, _ in surfaces] == [t for t, _ in listed]
    n_fluid = summary["fluid_particles"]
    for (t, name), (_, surface_name) in zip(listed, surfaces):
        assert surface_name == name.replace("frame_", "surface_")
        fluid = meshio.read(out / name).points[:n_fluid]
        mesh = meshio.read(out / surface_name)
        triangles = mesh_triangles(mesh)
        assert len(triangles) > 100, surface_name
        assert triangles.min() >= 0 and triangles.max() < len(mesh.points)
        # Closed, up to the odd non-manifold corner of marching cubes.
        assert closed_share(triangles) > 0.99, surface_name
        # Every vertex lies within a kernel support (4 r) of a fluid particle,
        assert nearest_distance(mesh.points, fluid).max() < 4 * RADIUS, surface_name
        # and the surface reaches out around the fluid.
        assert (mesh.points.min(axis=0) < fluid.min(axis=0)).all(), surface_name
        assert (mesh.points.max(axis=0) > fluid.max(axis=0)).all(), surface_name
        # The OBJ beside it is the same mesh.
        obj = meshio.read(out / surface_name.replace(".vtk", ".obj"))
        assert len(obj.points) == len(mesh.points)
        np.testing.assert_allclose(obj.points, mesh.points, atol=1e-5)
        np.testing.assert_array_equal(mesh_triangles(obj), triangles)
