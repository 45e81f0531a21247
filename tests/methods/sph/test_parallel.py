"""Parallel kernels against serial runs, run-to-run reproducibility, and the
windowed column grid against a dense one (issue: speed).

The interaction pass is a gather: each particle's sums are accumulated by one
thread in a fixed neighbour order, so the thread count cannot change them;
the tests allow floating-point reassociation (1e-12 relative) all the same.
"""
import numba
import numpy as np
import pytest
from scipy.spatial import cKDTree

from landlab_lava.grids.column_grid import ColumnGrid
from landlab_lava.grids.terrain import Terrain
from landlab_lava.methods.sph.bundles import Constants, PairTerms, Rates, State
from landlab_lava.methods.sph.ground import ground_bundle
from landlab_lava.methods.sph.passes import interaction_rates
from landlab_lava.methods.sph.terms.pressure import state_equation

#: Enough particles that a parallel loop really splits (pipeline.SERIAL_BELOW
#: only applies in ``advance``; these tests call the kernels and ``step``).
N_CLOUD = 4000

two_threads = pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2,
                                 reason="numba has a single thread here")


def with_threads(k, fn, *args):
    old = numba.get_num_threads()
    numba.set_num_threads(k)
    try:
        return fn(*args)
    finally:
        numba.set_num_threads(old)


def cloud(n=N_CLOUD, seed=1, h=0.06):
    """A lumpy slab of particles, jittered off a lattice, moving."""
    rng = np.random.default_rng(seed)
    side = int(round((n / 6) ** 0.5))
    i, j, k = np.meshgrid(np.arange(side), np.arange(side), np.arange(6), indexing="ij")
    spacing = h / 1.2
    x = (i.ravel() + 0.2 * rng.random(i.size)) * spacing
    y = (j.ravel() + 0.2 * rng.random(i.size)) * spacing
    z = (k.ravel() + 0.2 * rng.random(i.size)) * spacing + 0.02
    v = rng.normal(0.0, 0.2, (3, x.size))
    rho = 2500.0 * (1.0 + rng.uniform(-0.005, 0.01, x.size))
    mu = rng.uniform(1.0, 10.0, x.size)
    t = rng.uniform(1000.0, 1200.0, x.size)
    return x, y, z, v, rho, mu, t, h, spacing


def interaction(x, y, z, v, rho, mu, t, h, spacing, strain=True, relaxation=False):
    grid = ColumnGrid(2.0 * h, anchor=(0.0, 0.0))
    o = grid.build(x, y, z)
    n = x.size
    pressure = state_equation(rho[o], 2500.0, 100.0)
    terrain = Terrain(np.zeros((3, 3)), np.zeros((3, 3), dtype=np.int8), (10.0, 10.0),
                      (-1.0, -1.0))
    out = Rates(*(np.zeros(n) for _ in range(9)))  # mean velocities only with relaxation
    state = State(x[o], y[o], z[o], v[0][o], v[1][o], v[2][o], rho[o], t[o])
    constants = Constants(2500.0 * spacing**3, h, spacing, 2500.0, 10.0, 9.81, 0.0, 0.1,
                          0.05, 1.5, 1200.0)
    terms = PairTerms(pressure=True, artificial_viscosity=True, density_diffusion=True,
                      laminar_viscosity=not relaxation, relaxation=relaxation,
                      conduction=True, strain=strain)
    interaction_rates(state, pressure, mu[o], constants, terms, grid.bundle(),
                      ground_bundle(terrain, h), out)
    return out


@two_threads
@pytest.mark.parametrize("relaxation", [False, True])
def test_interaction_pass_parallel_equals_serial(relaxation):
    data = cloud()
    serial = with_threads(1, interaction, *data, True, relaxation)
    parallel = with_threads(2, interaction, *data, True, relaxation)
    for a, b in zip(serial, parallel):
        scale = np.max(np.abs(a)) + 1e-300
        assert np.max(np.abs(a - b)) <= 1e-12 * scale


def test_interaction_pass_bitwise_run_to_run():
    data = cloud(seed=2)
    threads = min(2, numba.config.NUMBA_NUM_THREADS)
    first = with_threads(threads, interaction, *data)
    second = with_threads(threads, interaction, *data)
    for a, b in zip(first, second):
        assert np.array_equal(a, b)


def dam_break_solver(n=3000):
    from landlab import RasterModelGrid

    from landlab_lava import LavaFlow
    from landlab_lava.rheology import Newtonian

    grid = RasterModelGrid((12, 16), xy_spacing=0.1)
    grid.add_zeros("topographic__elevation", at="node")
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    lava = LavaFlow(grid, particle_spacing=0.05, rheology=Newtonian(50.0), thermal=True)
    lava.add_lava(box=((0.05, 0.55), (0.05, 1.05), 0.3))
    assert lava.method.particles.n >= 1000
    return lava.method


def run_steps(steps=15):
    solver = dam_break_solver()
    for _ in range(steps):
        solver.step(1.0)
    p = solver.particles
    order = np.argsort(p.ident)
    return {name: getattr(p, name)[order].copy()
            for name in ("x", "y", "z", "vx", "vy", "vz", "density", "temperature")}


@two_threads
def test_solver_steps_parallel_equal_serial():
    """Whole steps (grid, interaction, surface, integration) on 1 and 2
    threads, above the serial threshold."""
    serial = with_threads(1, run_steps)
    parallel = with_threads(2, run_steps)
    for name, a in serial.items():
        b = parallel[name]
        scale = np.max(np.abs(a)) + 1e-300
        assert np.max(np.abs(a - b)) <= 1e-12 * scale, name


def test_solver_steps_bitwise_run_to_run():
    threads = min(2, numba.config.NUMBA_NUM_THREADS)
    first = with_threads(threads, run_steps, 8)
    second = with_threads(threads, run_steps, 8)
    for name, a in first.items():
        assert np.array_equal(a, second[name]), name


def neighbour_sets(grid, x, y, z, ids):
    """Neighbour pairs ``{(id_i, id_j)}`` from a built grid (sorted arrays)."""
    offsets, neighbours = grid.neighbour_lists(x, y, z)
    counts = np.diff(offsets)
    i = np.repeat(np.arange(x.size), counts)
    return set(zip(ids[i].tolist(), ids[neighbours].tolist()))


@pytest.mark.parametrize("anchor", [(0.0, 0.0), (-0.37, 1.91)])
def test_windowed_grid_matches_dense_grid(anchor):
    """The window over the lava gives the same neighbours as a grid that
    covers a whole 60 m DEM (forced by two far particles at its corners),
    and as a k-d tree."""
    x, y, z, _, _, _, _, h, _ = cloud(n=3000, seed=3)
    x = x + 23.0
    y = y + 31.0
    radius = 2.0 * h
    extent = 60.0
    n = x.size

    windowed = ColumnGrid(radius, anchor=anchor)
    o = windowed.build(x, y, z)
    ids = np.arange(n)
    sparse = neighbour_sets(windowed, x[o], y[o], z[o], ids[o])

    xd = np.concatenate([x, [anchor[0], anchor[0] + extent]])
    yd = np.concatenate([y, [anchor[1], anchor[1] + extent]])
    zd = np.concatenate([z, [0.0, 0.0]])
    dense = ColumnGrid(radius, anchor=anchor)
    od = dense.build(xd, yd, zd)
    idd = np.arange(n + 2)
    full = neighbour_sets(dense, xd[od], yd[od], zd[od], idd[od])
    assert dense.n_columns > 100 * windowed.n_columns
    assert all(a < n and b < n for a, b in full)  # the corner particles are alone
    assert sparse == full

    tree = cKDTree(np.column_stack([x, y, z]))
    pairs = tree.query_pairs(radius, output_type="ndarray")
    brute = set(map(tuple, pairs.tolist())) | set(map(tuple, pairs[:, ::-1].tolist()))
    for a, b in sparse ^ brute:  # only pairs a hair from the radius may differ
        r = np.sqrt((x[a] - x[b]) ** 2 + (y[a] - y[b]) ** 2 + (z[a] - z[b]) ** 2)
        assert abs(r - radius) < 1e-12 * radius


def test_window_size_follows_the_lava_not_the_dem():
    x, y, z, _, _, _, _, h, _ = cloud(n=2000, seed=4)
    sizes = []
    for anchor in [(0.0, 0.0), (-1000.0, -1000.0)]:  # 200 m and 2 km DEMs
        grid = ColumnGrid(2.0 * h, anchor=anchor)
        grid.build(x + 5.0, y + 5.0, z)
        sizes.append((grid.n_columns, grid.n_cells))
    assert abs(sizes[0][0] - sizes[1][0]) <= sizes[0][0] ** 0.5 * 4 + 4


def _implicit_run(threads, monkeypatch):
    from landlab import RasterModelGrid

    from landlab_lava import LavaFlow
    from landlab_lava.methods.sph import pipeline
    from landlab_lava.rheology import Newtonian

    monkeypatch.setattr(pipeline, "SERIAL_BELOW", 0)  # parallel kernels at any size
    grid = RasterModelGrid((16, 16), xy_spacing=0.1)
    grid.add_zeros("topographic__elevation", at="node")
    lava = LavaFlow(grid, particle_spacing=0.05, rheology=Newtonian(1250.0), thermal=True,
                    method="implicit")
    lava.add_lava(x=0.75, y=0.75, radius=0.4, height=0.25, temperature=1100.0)
    with_threads(threads, lava.run_one_step, 1.0)
    p = lava.particles
    order = np.argsort(p.particle.values)
    return {name: p[name].values[order] for name in ("x", "y", "z", "vx", "vy", "vz",
                                                     "density", "temperature")}


@two_threads
def test_the_implicit_method_is_bitwise_the_same_on_one_and_two_threads(monkeypatch):
    """Its sums (conjugate gradients' dot products, the density error) add
    fixed blocks in order: a prange reduction split them where the threads
    did, and 1 and 2 threads differed by up to 3e-13 m."""
    one = _implicit_run(1, monkeypatch)
    two = _implicit_run(2, monkeypatch)
    for name, values in one.items():
        assert np.array_equal(values, two[name]), name
