"""Wendland C2 kernel (methods/sph/kernels.py) and the wall functions (methods/sph/ground.py).

The wall functions are checked against a brute-force quadrature of the SPH
sums they stand for: with the particle at the origin, the plane at ``z = -d``
and the wall region ``z' < -d`` (unit normal ``n = +z`` into the lava),

- ``A(d) = int_wall F(r) (x_i - x').n dV'`` (normal part of ``int grad W``),
- ``B(d) = int_wall F(r) ((x_i - x').n)^2 dV'``,
- ``T(d) = int_wall F(r) ((x_i - x').t)^2 dV'`` for a tangent ``t``,
- ``G(d) = int_wall W dV'`` (the hidden share of the kernel; fourth table
  row, read by ``hidden_share``, where the module has it),

where ``grad_i W = F(r) (x_i - x')``. Over the whole space ``B = T = -1``.
"""
import math

import numpy as np
import pytest
from scipy import integrate

from landlab_lava.methods.sph import ground as boundary
from landlab_lava.methods.sph.ground import TABLE_SIZE, WALL_TABLE, wall_functions, wall_tables
from landlab_lava.methods.sph.kernels import (
    SMOOTHING_RATIO,
    kernel_gradient_factor,
    kernel_second_moment,
    kernel_value,
    wendland_f,
    wendland_w,
)

H_VALUES = [1e-3, 0.05, 0.6, 1.0, 2.4, 37.0]


# ------------------------------------------------------------------ kernel
@pytest.mark.parametrize("h", H_VALUES)
def test_kernel_is_normalised(h):
    """int W dV over the support sphere is 1."""
    value, err = integrate.quad(
        lambda r: 4.0 * math.pi * r * r * float(kernel_value(r, h)), 0.0, 2.0 * h,
        epsabs=0.0, epsrel=1e-12, limit=200)
    assert abs(value - 1.0) < 1e-6


@pytest.mark.parametrize("h", [0.05, 1.0, 37.0])
def test_kernel_is_normalised_in_3d(h):
    """Same, by a 3D midpoint sum on a lattice (no radial symmetry assumed)."""
    n = 120
    c = (np.arange(n) + 0.5) / n * 4.0 * h - 2.0 * h
    dv = (4.0 * h / n) ** 3
    x, y = np.meshgrid(c, c, indexing="ij")
    total = 0.0
    for zk in c:
        total += kernel_value(np.sqrt(x * x + y * y + zk * zk), h).sum() * dv
    assert total == pytest.approx(1.0, abs=2e-4)


@pytest.mark.parametrize("h", H_VALUES)
def test_gradient_factor_times_r_is_derivative_of_value(h):
    r = np.linspace(0.02, 1.98, 99) * h
    step = 1e-5 * h
    numeric = (kernel_value(r + step, h) - kernel_value(r - step, h)) / (2.0 * step)
    analytic = kernel_gradient_factor(r, h) * r
    scale = np.abs(analytic).max()
    np.testing.assert_allclose(analytic, numeric, rtol=1e-6, atol=1e-8 * scale)
    assert np.all(analytic < 0.0)  # monotonic decreasing in the support


@pytest.mark.parametrize("h", [0.05, 1.0, 37.0])
def test_gradient_factor_is_finite_at_origin(h):
    f0 = float(kernel_gradient_factor(0.0, h))
    assert f0 == pytest.approx(-105.0 / (16.0 * math.pi * h**5), rel=1e-14)
    assert float(wendland_f(0.0, h)) == pytest.approx(f0, rel=1e-14)
    # dW/dr -> 0 at r = 0 and at r = 2h (C2 at both ends)
    assert float(kernel_value(0.0, h)) == pytest.approx(21.0 / (16.0 * math.pi * h**3))


@pytest.mark.parametrize("h", H_VALUES)
def test_numba_scalar_versions_equal_numpy_arrays(h):
    r = np.concatenate([np.linspace(0.0, 2.5, 251) * h, [2.0 * h, 1.9999999 * h, 3.0 * h]])
    w = np.array([wendland_w(float(v), h) for v in r])
    f = np.array([wendland_f(float(v), h) for v in r])
    np.testing.assert_allclose(w, kernel_value(r, h), rtol=1e-13, atol=0.0)
    np.testing.assert_allclose(f, kernel_gradient_factor(r, h), rtol=1e-13, atol=0.0)


def test_array_versions_out_argument():
    r = np.linspace(0.0, 2.0, 11)
    out = np.empty_like(r)
    assert kernel_value(r, 1.0, out=out) is out
    np.testing.assert_array_equal(out, kernel_value(r, 1.0))
    assert kernel_gradient_factor(r, 1.0, out=out) is out
    np.testing.assert_array_equal(out, kernel_gradient_factor(r, 1.0))


@pytest.mark.parametrize("h", H_VALUES)
def test_compact_support(h):
    beyond = np.array([2.0, 2.0 + 1e-12, 2.1, 3.0, 100.0]) * h
    assert np.all(kernel_value(beyond, h) == 0.0)
    assert np.all(kernel_gradient_factor(beyond, h) == 0.0)
    for r in beyond:
        assert wendland_w(float(r), h) == 0.0
        assert wendland_f(float(r), h) == 0.0
    inside = np.linspace(0.0, 1.999, 500) * h
    assert np.all(kernel_value(inside, h) > 0.0)
    assert np.all(kernel_gradient_factor(inside, h) < 0.0)
    # continuous at the edge
    assert float(kernel_value(2.0 * h * (1.0 - 1e-6), h)) < 1e-20 / h**3


def test_smoothing_ratio():
    assert SMOOTHING_RATIO == pytest.approx(1.2)


def test_second_moment_exact_value():
    """m2 = int W r^2 dV = 4 pi (21 / 16 pi) h^2 int_0^2 (1-q/2)^4 (1+2q) q^4 dq
    = (21/4) (16/105) h^2 = 0.8 h^2."""
    exact_integral, _ = integrate.quad(
        lambda q: (1.0 - 0.5 * q) ** 4 * (1.0 + 2.0 * q) * q**4, 0.0, 2.0,
        epsabs=0.0, epsrel=1e-13)
    assert exact_integral == pytest.approx(16.0 / 105.0, rel=1e-12)
    assert 21.0 / 4.0 * exact_integral == pytest.approx(0.8, rel=1e-12)
    assert kernel_second_moment(1.0) == pytest.approx(0.8, rel=1e-7)


@pytest.mark.parametrize("h", H_VALUES)
def test_second_moment_against_quadrature_and_scaling(h):
    direct, _ = integrate.quad(
        lambda r: 4.0 * math.pi * r**4 * float(kernel_value(r, h)), 0.0, 2.0 * h,
        epsabs=0.0, epsrel=1e-12, limit=200)
    m2 = kernel_second_moment(h)
    assert isinstance(m2, float)
    assert m2 == pytest.approx(direct, rel=1e-7)
    assert m2 == pytest.approx(0.8 * h**2, rel=1e-7)
    assert m2 / h**2 == pytest.approx(kernel_second_moment(1.0), rel=1e-9)


# ----------------------------------------------------------- wall functions
def _wall_quadrature(d, h=1.0, n=200):
    """Brute-force ``(A, B, T)`` by a 3D midpoint sum over the wall region."""
    step = 4.0 * h / n
    c = (np.arange(n) + 0.5) * step - 2.0 * h
    x, y = np.meshgrid(c, c, indexing="ij")
    nz = max(int(math.ceil((2.0 * h - d) / step)), 1)
    dz = (2.0 * h - d) / nz
    dv = step * step * dz
    a = b = t = g = 0.0
    for k in range(nz):
        zp = -d - (k + 0.5) * dz  # x' below the plane
        r = np.sqrt(x * x + y * y + zp * zp)
        f = kernel_gradient_factor(r, h)
        normal = -zp  # (x_i - x').n
        a += (f * normal).sum() * dv
        b += (f * normal * normal).sum() * dv
        t += (f * x * x).sum() * dv  # tangent t = x
        g += kernel_value(r, h).sum() * dv
    return a, b, t, g


def _table_d(h=1.0):
    return np.linspace(0.0, 2.0, TABLE_SIZE) * h


def test_wall_table_shape_and_module_table():
    table = wall_tables()
    assert table.ndim == 2 and table.shape[0] >= 3 and table.shape[1] == TABLE_SIZE
    assert table.flags.c_contiguous
    np.testing.assert_array_equal(table, WALL_TABLE)


def test_wall_table_at_the_plane_is_half_the_full_space_value():
    a, b, t = WALL_TABLE[:3, 0]
    assert b == pytest.approx(-0.5, abs=1e-6)
    assert t == pytest.approx(-0.5, abs=1e-6)
    # A(0) h = -2 pi int_0^2 s W(s) ds = -3/4 exactly
    exact_a0, _ = integrate.quad(lambda s: -2.0 * math.pi * s * float(kernel_value(s, 1.0)),
                                 0.0, 2.0, epsabs=0.0, epsrel=1e-12)
    assert exact_a0 == pytest.approx(-0.75, rel=1e-12)
    assert a == pytest.approx(-0.75, rel=1e-6)


def test_full_space_moments_are_minus_one():
    """The reason the half value is -1/2: int F r_n^2 dV = int F r_t^2 dV = -1."""
    full_b, _ = integrate.quad(
        lambda r: 4.0 * math.pi / 3.0 * r**4 * float(kernel_gradient_factor(r, 1.0)),
        0.0, 2.0, epsabs=0.0, epsrel=1e-12)
    assert full_b == pytest.approx(-1.0, rel=1e-9)


def test_wall_table_vanishes_beyond_support():
    np.testing.assert_allclose(WALL_TABLE[:, -1], 0.0, atol=1e-15)
    for h in (0.3, 1.0, 4.0):
        for d in (2.0 * h, 2.0 * h * (1 + 1e-12), 2.5 * h, 100.0 * h):
            assert wall_functions(d, h, WALL_TABLE) == (0.0, 0.0, 0.0)
            if hasattr(boundary, "hidden_share"):
                assert boundary.hidden_share(d, h, WALL_TABLE) == 0.0


def test_hidden_share_row():
    """G = int_wall W dV: 1/2 at the plane, 0 beyond 2h, decreasing."""
    if WALL_TABLE.shape[0] < 4 or not hasattr(boundary, "hidden_share"):
        pytest.skip("no hidden-share row in this version of boundary.py")
    g = WALL_TABLE[3]
    assert g[0] == pytest.approx(0.5, abs=1e-6)
    assert g[-1] == 0.0
    assert np.all(g[:-1] > 0.0) and np.all(np.diff(g) < 0.0)
    for h in (0.2, 3.0):
        for d in np.linspace(0.0, 2.0 * h, 37):
            assert boundary.hidden_share(d, h, WALL_TABLE) == pytest.approx(
                np.interp(d, _table_d(h), g), rel=1e-9, abs=1e-12)


def test_wall_a_is_negative_and_increasing():
    a = WALL_TABLE[0]
    assert np.all(a[:-1] < 0.0)
    assert np.all(np.diff(a) > 0.0)
    # B and T are also negative inside the support and rise to zero
    assert np.all(WALL_TABLE[1, :-1] < 0.0) and np.all(np.diff(WALL_TABLE[1]) > 0.0)
    assert np.all(WALL_TABLE[2, :-1] < 0.0) and np.all(np.diff(WALL_TABLE[2]) > 0.0)


def test_wall_a_matches_closed_form():
    """A(d) h = -2 pi int_d^2 s W(s) ds, by adaptive quadrature."""
    d = _table_d()
    for k in range(0, TABLE_SIZE, 128):
        exact, _ = integrate.quad(lambda s: -2.0 * math.pi * s * float(kernel_value(s, 1.0)),
                                  d[k], 2.0, epsabs=1e-12, epsrel=1e-10)
        assert WALL_TABLE[0, k] == pytest.approx(exact, rel=1e-6, abs=1e-9)


@pytest.mark.parametrize("q", [0.0, 0.5, 1.2])
def test_wall_functions_match_brute_force_quadrature(q):
    """A, B, T against a 3D quadrature of the SPH sums over the half-space."""
    h = 1.0
    a_bf, b_bf, t_bf, g_bf = _wall_quadrature(q * h, h)
    a, b, t = wall_functions(q * h, h, WALL_TABLE)
    assert a == pytest.approx(a_bf, rel=0.01)
    assert b == pytest.approx(b_bf, rel=0.01)
    assert t == pytest.approx(t_bf, rel=0.01)
    if hasattr(boundary, "hidden_share"):
        assert boundary.hidden_share(q * h, h, WALL_TABLE) == pytest.approx(g_bf, rel=0.01)


def test_wall_a_scales_as_one_over_h():
    """A at fixed d / h scales as 1 / h (checked by brute force at h = 0.25)."""
    h = 0.25
    a_bf, b_bf, t_bf, _ = _wall_quadrature(0.5 * h, h, n=160)
    a, b, t = wall_functions(0.5 * h, h, WALL_TABLE)
    assert a == pytest.approx(a_bf, rel=0.01)
    assert b == pytest.approx(b_bf, rel=0.01)
    assert t == pytest.approx(t_bf, rel=0.01)
    a1, b1, t1 = wall_functions(0.5, 1.0, WALL_TABLE)
    assert a == pytest.approx(a1 / h, rel=1e-12)
    assert (b, t) == pytest.approx((b1, t1), rel=1e-12)


@pytest.mark.parametrize("h", [0.2, 1.0, 3.0])
def test_wall_functions_interpolate_the_table(h):
    d_nodes = _table_d(h)
    # at table nodes: the table itself
    for k in list(range(0, TABLE_SIZE - 1, 97)) + [TABLE_SIZE - 2]:
        a, b, t = wall_functions(d_nodes[k], h, WALL_TABLE)
        assert a == pytest.approx(WALL_TABLE[0, k] / h, rel=1e-9, abs=1e-12)
        assert b == pytest.approx(WALL_TABLE[1, k], rel=1e-9, abs=1e-12)
        assert t == pytest.approx(WALL_TABLE[2, k], rel=1e-9, abs=1e-12)
    # between nodes: linear interpolation
    rng = np.random.default_rng(42)
    for d in rng.uniform(0.0, 2.0 * h, 200):
        a, b, t = wall_functions(d, h, WALL_TABLE)
        assert a == pytest.approx(np.interp(d, d_nodes, WALL_TABLE[0]) / h, rel=1e-9, abs=1e-12)
        assert b == pytest.approx(np.interp(d, d_nodes, WALL_TABLE[1]), rel=1e-9, abs=1e-12)
        assert t == pytest.approx(np.interp(d, d_nodes, WALL_TABLE[2]), rel=1e-9, abs=1e-12)


def test_wall_functions_below_zero_read_as_zero():
    assert wall_functions(-0.3, 1.0, WALL_TABLE) == wall_functions(0.0, 1.0, WALL_TABLE)
    a, b, t = wall_functions(0.0, 2.0, WALL_TABLE)
    assert a == pytest.approx(WALL_TABLE[0, 0] / 2.0)
    assert (b, t) == pytest.approx((-0.5, -0.5), abs=1e-6)


def test_wall_tables_other_size_agree():
    coarse = wall_tables(size=257)
    np.testing.assert_allclose(coarse, WALL_TABLE[:, ::8], rtol=1e-5, atol=1e-8)
