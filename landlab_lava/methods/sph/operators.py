"""Kernels of the implicit method (``method="implicit"``): an implicit
viscosity solve and an incompressible pressure solve.

Both act on one step's neighbour list (CSR ``offsets, neighbours`` from
:meth:`landlab_lava.grids.column_grid.ColumnGrid.neighbour_lists`) with the
kernel factor ``F_ij = (dW/dr)/r`` of each listed pair (:func:`pair_factors`),
so the solvers' iterations visit the neighbours without searching again.

**Viscosity** (backward Euler on the Morris et al. 1997 operator, in the
manner of Weiler et al. 2018). The laminar term of the explicit scheme,
``a_i = sum_j m (mu_i + mu_j) / (rho_i rho_j) F_ij r^2 / (r^2 + 0.01 h^2)
(v_i - v_j)``, is ``-(L v)_i`` for the graph Laplacian ``L`` with the pair
weights ``w_ij = -m (mu_i + mu_j) / (rho_i rho_j) F_ij r^2 / (r^2 + 0.01 h^2)
>= 0`` (:func:`viscous_weights`), symmetric in ``i, j``. The ground and
walls add a 3 x 3 block ``D_i = sum_planes K_n n n^T + K_t (I - n n^T)``
per particle (the semi-analytical wall drag of :mod:`.ground`,
:func:`wall_terms`). The step solves ``(I + dt (L + D)) v = b``
(:func:`apply_viscous_operator`) by Jacobi-preconditioned conjugate
gradients (:func:`viscous_solve`); ``I + dt (L + D)`` is symmetric positive
definite, so CG converges for any ``dt``.

**Pressure** (implicit incompressible SPH, Ihmsen et al. 2014). With
``v = v* + dt a^p(p)`` (:mod:`landlab_lava.methods.implicit` applies
``a^p`` through the viscous operator, ``v = v* + (I + dt (L + D))^-1 dt
a^p(p)``, and solves the Schur complement ``dt^2 D (I + dt (L + D))^-1
D^T`` in place of ``dt^2 D D^T`` below; the kernels are the same), the
pressure acceleration
``a^p_i = -sum_j m (p_i / rho_i^2 + p_j / rho_j^2) F_ij x_ij - (2 p_i / rho_i) g_i``
(:func:`pressure_accelerations`; ``g_i = sum_planes A n``, the wall's share
of the kernel gradient) and the predicted density
``rho*_i = rho_i + dt (sum_j m (v_i - v_j) . F_ij x_ij + 2 rho_i v_i . g_i)``
(:func:`divergence`, ``D v``), the pressures that bring the compressed
particles to the rest density solve ``dt^2 D D^T q = rho*(v*) - rho0`` for
``q = p / rho^2`` on the set of particles under pressure, by
Jacobi-preconditioned conjugate gradients (the diagonal from
:func:`pressure_diagonal`); particles that would pull (``p < 0``) leave
the set and the solve is repeated. Pressure never goes negative: a free
surface is free.

The wall continuum is a mirror image of the particle, in pressure (the
factor 2 of the wall's push, as in the explicit scheme) and in normal
velocity (the factor 2 of its continuity share, where the explicit scheme
has a wall at rest). With both, the pressure acceleration is the negative
adjoint of the discrete divergence, ``a^p = -D^T (p / rho^2)``, so the
pressure system ``dt^2 D D^T`` is symmetric positive definite in
``p / rho^2`` and conjugate gradients apply; a resting pool
still balances exactly (the hydrostatic wall terms ``B``, ``T`` of the
explicit scheme come with gravity).

References
----------
Ihmsen, M., Cornelis, J., Solenthaler, B., Horvath, C., & Teschner, M.
(2014). Implicit incompressible SPH. IEEE Trans. Vis. Comput. Graph. 20(3),
426-435.

Weiler, M., Koschier, D., Brand, M., & Bender, J. (2018). A physically
consistent implicit viscosity solver for SPH fluids. Comput. Graph. Forum
37(2), 145-155.

Morris, J. P., Fox, P. J., & Zhu, Y. (1997). Modeling low Reynolds number
incompressible flows using SPH. J. Comput. Phys. 136, 214-226.
"""
import math

import numpy as np
from numba import njit, prange

from collections import namedtuple

from .ground import N_PLANES, boundary_planes, hidden_share, wall_functions
from .kernels import wendland_f, wendland_w

#: One step's neighbour pairs: CSR ``offsets`` and ``neighbours`` (from
#: :meth:`~landlab_lava.grids.column_grid.ColumnGrid.neighbour_lists`), and
#: per pair the kernel factor ``F_ij`` and the squared distance
#: (:func:`pair_factors`).
Pairs = namedtuple("Pairs", ["offsets", "neighbours", "factors", "distance2"])

@njit(parallel=True, cache=True)
def pair_factors(x, y, z, h, offsets, neighbours, out, distance2):
    """``out[k] = F(r_ij) = (dW/dr)/r`` and ``distance2[k] = r_ij^2`` for
    each listed pair ``k`` (the other kernels read them, not the positions)."""
    for i in prange(x.shape[0]):
        for k in range(offsets[i], offsets[i + 1]):
            j = neighbours[k]
            dx = x[i] - x[j]
            dy = y[i] - y[j]
            dz = z[i] - z[j]
            r2 = dx * dx + dy * dy + dz * dz
            distance2[k] = r2
            out[k] = wendland_f(math.sqrt(r2), h)
    return out


def lattice_kernel_sum(spacing, h):
    """``s^3 sum_k W(|k| s)`` over a cubic lattice of spacing ``s``: the
    density of resting lava, in units of ``m / s^3``, that
    :func:`summation_density` divides by, so that lava on the lattice it was
    added on is exactly at the rest density.

    Examples
    --------
    >>> from landlab_lava.methods.sph.operators import lattice_kernel_sum
    >>> round(lattice_kernel_sum(1.0, 1.2), 4)  # near 1, as W integrates to 1
    1.0175
    """
    reach = int(np.ceil(2.0 * h / spacing))
    k = np.arange(-reach, reach + 1)
    r = spacing * np.sqrt(k[:, None, None] ** 2 + k[None, :, None] ** 2 + k[None, None, :] ** 2)
    q = r / h
    t = np.clip(1.0 - 0.5 * q, 0.0, None)
    w = 21.0 / (16.0 * np.pi * h**3) * t**4 * (1.0 + 2.0 * q)
    return float(spacing**3 * w.sum())


def lattice_wall_ratio(spacing, h, table, layers=None):
    """``r_k = G_lattice / G`` at the distances ``d_k = (k + 1/2) s`` of the
    layers of lava added on its lattice over a plane: the share of the
    lattice's kernel sum the plane hides (the layers beyond it), over the
    continuum share ``G(d_k)`` (:func:`~.ground.hidden_share`).
    :func:`summation_density` scales ``G`` by ``r`` (interpolated in ``d``),
    so that lava on its lattice by the ground or a wall reads the rest
    density, as it does inside (with ``G`` alone its first layer read 3.7 %
    high and was pushed off the ground, the lava swelling).

    Examples
    --------
    >>> from landlab_lava.methods.sph.ground import wall_tables
    >>> from landlab_lava.methods.sph.operators import lattice_wall_ratio
    >>> r = lattice_wall_ratio(1.0, 1.2, wall_tables())
    >>> r.shape, bool(0.8 < r[0] < 0.9)
    ((2,), True)
    """
    reach = int(np.ceil(2.0 * h / spacing))
    k = np.arange(-reach, reach + 1)
    a, b = np.meshgrid(k, k, indexing="ij")
    in_plane = (a * a + b * b).ravel()
    layer_sum = np.empty(k.size)
    for m, j in enumerate(k):
        q = spacing * np.sqrt(in_plane + j * j) / h
        t = np.clip(1.0 - 0.5 * q, 0.0, None)
        layer_sum[m] = (spacing**3 * 21.0 / (16.0 * np.pi * h**3) * t**4 * (1.0 + 2.0 * q)).sum()
    total = layer_sum.sum()
    n = layers if layers is not None else int(np.ceil(2.0 * h / spacing - 0.5))
    ratio = np.ones(max(n, 1))
    for layer in range(n):
        hidden_lattice = layer_sum[k < -layer].sum() / total
        d = (layer + 0.5) * spacing
        hidden = hidden_share(d, h, table)
        ratio[layer] = hidden_lattice / hidden if hidden > 0.0 else 1.0
    return ratio


@njit(cache=True, inline="always")
def _wall_ratio(d, spacing, ratio):
    u = d / spacing - 0.5
    last = ratio.shape[0] - 1
    if u <= 0.0:
        return ratio[0]
    if u >= last:
        return ratio[last]
    k = int(u)
    f = u - k
    return (1.0 - f) * ratio[k] + f * ratio[k + 1]


@njit(parallel=True, cache=True)
def summation_density(x, y, z, mass, h, pairs, lattice_sum, ground, out, hidden_out,
                      spacing, wall_ratio):
    """``out_i = m sum_j W_ij / (L (1 - G_i))``, self included: the density
    of the particles as they stand, with ``G_i`` the share of the kernel the
    ground and walls hide (:func:`~.ground.hidden_share`, scaled by the
    :func:`lattice_wall_ratio` ``wall_ratio`` of particles ``spacing``
    apart; at most 0.5 is made up for) and ``L`` the
    :func:`lattice_kernel_sum`, so that lava on its lattice is at ``m /
    s^3``, the rest density, inside and by a wall. A particle at a free
    surface reads below it: nothing holds it there. ``hidden_out``
    receives ``G_i``."""
    offsets = pairs.offsets
    distance2 = pairs.distance2
    # arrays out of their tuple before the loop (see column_window)
    height, kind, table = ground.height, ground.kind, ground.table
    for i in prange(x.shape[0]):
        total = wendland_w(0.0, h)
        for k in range(offsets[i], offsets[i + 1]):
            total += wendland_w(math.sqrt(distance2[k]), h)
        planes = boundary_planes(x[i], y[i], z[i], ground, height, kind)
        hidden = 0.0
        for p in range(N_PLANES):
            d = planes[p][0]
            hidden += hidden_share(d, h, table) * _wall_ratio(d, spacing, wall_ratio)
        out[i] = mass * total / (lattice_sum * (1.0 - min(hidden, 0.5)))
        hidden_out[i] = hidden
    return out


@njit(parallel=True, cache=True)
def viscous_weights(density, viscosity, mass, h, pairs, out):
    """``out[k] = w_ij = -m (mu_i + mu_j) / (rho_i rho_j) F_ij r^2 / (r^2 + 0.01 h^2)``.

    The weights of the Morris viscous operator as a graph Laplacian; they are
    symmetric in ``i, j`` and never negative (``F <= 0``).
    """
    offsets, neighbours, factors, distance2 = pairs
    eta2 = 0.01 * h * h
    for i in prange(density.shape[0]):
        for k in range(offsets[i], offsets[i + 1]):
            j = neighbours[k]
            r2 = distance2[k]
            out[k] = (-mass * (viscosity[i] + viscosity[j]) / (density[i] * density[j])
                      * factors[k] * r2 / (r2 + eta2))
    return out


@njit(cache=True, inline="always")
def _add_drag(block, i, nx, ny, nz, normal_coefficient, tangential_coefficient):
    # K_n n n^T + K_t (I - n n^T), stored as xx yy zz xy xz yz
    dk = normal_coefficient - tangential_coefficient
    block[0, i] += tangential_coefficient + dk * nx * nx
    block[1, i] += tangential_coefficient + dk * ny * ny
    block[2, i] += tangential_coefficient + dk * nz * nz
    block[3, i] += dk * nx * ny
    block[4, i] += dk * nx * nz
    block[5, i] += dk * ny * nz


@njit(parallel=True, cache=True)
def wall_terms(x, y, z, density, viscosity, constants, ground, drag, wall_gradient):
    """The ground's and walls' shares of the implicit operators.

    ``drag[:, i]`` (xx, yy, zz, xy, xz, yz) is the block
    ``D_i = sum_planes K_n n n^T + K_t (I - n n^T)``, with
    ``K = -(2 mu_i / rho_i) A(d) / (d + slip)`` (``slip = 0`` for ``K_n``, the
    distance floored at half a spacing), as the explicit integrator applies it;
    ``wall_gradient[:, i]`` is ``g_i = sum_planes A(d) n``.
    """
    h = constants.h
    slip_length = constants.slip_length
    d_floor = 0.5 * constants.spacing
    height, kind, table = ground.height, ground.kind, ground.table
    for i in prange(x.shape[0]):
        for c in range(6):
            drag[c, i] = 0.0
        for c in range(3):
            wall_gradient[c, i] = 0.0
        scale = 2.0 * viscosity[i] / density[i]
        planes = boundary_planes(x[i], y[i], z[i], ground, height, kind)
        for p in range(N_PLANES):
            d, pnx, pny, pnz = planes[p]
            fa = wall_functions(d, h, table)[0]
            if fa == 0.0:
                continue
            dd = max(d, d_floor)
            _add_drag(drag, i, pnx, pny, pnz, -scale * fa / dd,
                      -scale * fa / (dd + slip_length))
            wall_gradient[0, i] += fa * pnx
            wall_gradient[1, i] += fa * pny
            wall_gradient[2, i] += fa * pnz


@njit(parallel=True, cache=True)
def apply_viscous_operator(v, dt, offsets, neighbours, weights, drag, out):
    """``out = (I + dt (L + D)) v``, ``(L v)_i = sum_j w_ij (v_i - v_j)``.

    ``v`` and ``out`` have shape ``(3, n)``; ``drag`` is the ``(6, n)`` block
    of :func:`wall_terms`.
    """
    for i in prange(v.shape[1]):
        vx = v[0, i]
        vy = v[1, i]
        vz = v[2, i]
        lx = 0.0
        ly = 0.0
        lz = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = neighbours[k]
            w = weights[k]
            lx += w * (vx - v[0, j])
            ly += w * (vy - v[1, j])
            lz += w * (vz - v[2, j])
        lx += drag[0, i] * vx + drag[3, i] * vy + drag[4, i] * vz
        ly += drag[3, i] * vx + drag[1, i] * vy + drag[5, i] * vz
        lz += drag[4, i] * vx + drag[5, i] * vy + drag[2, i] * vz
        out[0, i] = vx + dt * lx
        out[1, i] = vy + dt * ly
        out[2, i] = vz + dt * lz
    return out


@njit(parallel=True, cache=True)
def _viscous_diagonal(dt, offsets, neighbours, weights, drag, out):
    for i in prange(out.shape[1]):
        s = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            s += weights[k]
        for c in range(3):
            out[c, i] = 1.0 + dt * (s + drag[c, i])


#: Parallel sums add fixed blocks of this many entries, then the blocks in
#: order: the same bits whatever the number of threads (a ``prange``
#: reduction splits the sum where the threads do, which moved implicit runs by
#: 3e-13 m between 1 and 2 threads).
REDUCTION_BLOCK = 4096


@njit(cache=True)
def _dot(a, b):
    """``sum_i a_i . b_i`` over ``(3, n)`` arrays, in fixed blocks. On one
    thread: a few multiplications per particle, where a parallel region
    costs a wait on the other threads, one such wait per conjugate-gradient
    iteration fewer each (on 2 cores shared with another process, ~1 ms
    each: the implicit Huppert fixture case took 133 s on 2 threads, 9 s on
    one); the same bits either way."""
    n = a.shape[1]
    blocks = (n + REDUCTION_BLOCK - 1) // REDUCTION_BLOCK
    partial = np.zeros(blocks)
    for k in range(blocks):
        s = 0.0
        for i in range(k * REDUCTION_BLOCK, min(n, (k + 1) * REDUCTION_BLOCK)):
            s += a[0, i] * b[0, i] + a[1, i] * b[1, i] + a[2, i] * b[2, i]
        partial[k] = s
    total = 0.0
    for k in range(blocks):
        total += partial[k]
    return total


@njit(cache=True)
def fixed_order_dot(a, b):
    """``sum_i a_i b_i`` over 1-D arrays, in a fixed order (blocks of
    ``REDUCTION_BLOCK``, then the blocks' sums): the same bits on every
    machine, where ``a @ b`` takes the summation order of the BLAS build
    (numpy's wheels change it; through the pressure solve's stopping test
    that moved the implicit Huppert fixture by 2e-5 relative in 50 steps).

    Examples
    --------
    >>> import numpy as np
    >>> from landlab_lava.methods.sph.operators import fixed_order_dot
    >>> fixed_order_dot(np.arange(3.0), np.ones(3))
    3.0
    """
    n = a.shape[0]
    blocks = (n + REDUCTION_BLOCK - 1) // REDUCTION_BLOCK
    total = 0.0
    for k in range(blocks):
        s = 0.0
        for i in range(k * REDUCTION_BLOCK, min(n, (k + 1) * REDUCTION_BLOCK)):
            s += a[i] * b[i]
        total += s
    return total


@njit(cache=True)
def viscous_solve(rhs, dt, offsets, neighbours, weights, drag, tolerance, max_iterations,
                  v):
    """Solve ``(I + dt (L + D)) v = rhs`` by Jacobi-preconditioned CG.

    ``v`` holds the first guess and receives the solution. Stops when
    ``|rhs - A v| <= tolerance |rhs|``. Returns ``(iterations, relative residual)``.
    """
    n = rhs.shape[1]
    diagonal = np.empty((3, n))
    _viscous_diagonal(dt, offsets, neighbours, weights, drag, diagonal)
    residual = np.empty((3, n))
    apply_viscous_operator(v, dt, offsets, neighbours, weights, drag, residual)
    residual[:] = rhs - residual
    norm_rhs = math.sqrt(_dot(rhs, rhs))
    if norm_rhs == 0.0:
        v[:] = 0.0
        return 0, 0.0
    target = tolerance * norm_rhs
    z = residual / diagonal
    direction = z.copy()
    product = np.empty((3, n))
    rz = _dot(residual, z)
    norm = math.sqrt(_dot(residual, residual))
    iterations = 0
    while norm > target and iterations < max_iterations:
        apply_viscous_operator(direction, dt, offsets, neighbours, weights, drag, product)
        alpha = rz / _dot(direction, product)
        v += alpha * direction
        residual -= alpha * product
        z[:] = residual / diagonal
        rz_new = _dot(residual, z)
        direction[:] = z + (rz_new / rz) * direction
        rz = rz_new
        norm = math.sqrt(_dot(residual, residual))
        iterations += 1
    return iterations, norm / norm_rhs


@njit(parallel=True, cache=True)
def pressure_accelerations(x, y, z, density, pressure, mass, pairs, wall_gradient, out):
    """``out[:, i] = a^p_i = -sum_j m (p_i / rho_i^2 + p_j / rho_j^2) F_ij x_ij
    - (2 p_i / rho_i) g_i`` (Stora et al. 1999 eq. 2, and the wall's share)."""
    offsets, neighbours, factors = pairs.offsets, pairs.neighbours, pairs.factors
    for i in prange(x.shape[0]):
        rhoi = density[i]
        pi = pressure[i] / (rhoi * rhoi)
        ax = 0.0
        ay = 0.0
        az = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = neighbours[k]
            c = -mass * (pi + pressure[j] / (density[j] * density[j])) * factors[k]
            ax += c * (x[i] - x[j])
            ay += c * (y[i] - y[j])
            az += c * (z[i] - z[j])
        wall = -2.0 * pressure[i] / rhoi
        out[0, i] = ax + wall * wall_gradient[0, i]
        out[1, i] = ay + wall * wall_gradient[1, i]
        out[2, i] = az + wall * wall_gradient[2, i]
    return out


@njit(parallel=True, cache=True)
def divergence(x, y, z, density, v, mass, pairs, wall_gradient, pair_rate, out):
    """``out_i = (D v)_i = sum_j m (v_i - v_j) . F_ij x_ij + 2 rho_i v_i . g_i``,
    the density rate of the velocities ``v`` (3, n) with the mirror wall;
    ``pair_rate_i`` receives the pair sum alone."""
    offsets, neighbours, factors = pairs.offsets, pairs.neighbours, pairs.factors
    for i in prange(x.shape[0]):
        rate = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = neighbours[k]
            rate += mass * factors[k] * ((v[0, i] - v[0, j]) * (x[i] - x[j])
                                         + (v[1, i] - v[1, j]) * (y[i] - y[j])
                                         + (v[2, i] - v[2, j]) * (z[i] - z[j]))
        pair_rate[i] = rate
        out[i] = rate + 2.0 * density[i] * (v[0, i] * wall_gradient[0, i]
                                            + v[1, i] * wall_gradient[1, i]
                                            + v[2, i] * wall_gradient[2, i])
    return out


@njit(parallel=True, cache=True)
def pressure_diagonal(x, y, z, density, dt, mass, pairs, wall_gradient, out):
    """``out_i = a_ii = d rho*_i / d p_i
    = dt^2 (sum_j m (d_ii - m F_ij x_ij / rho_i^2) . F_ij x_ij + 2 rho_i d_ii . g_i)``,
    ``d_ii = -(m / rho_i^2) sum_j F_ij x_ij - (2 / rho_i) g_i`` (Ihmsen et al.
    2014, with the wall's share); negative wherever a particle has company."""
    offsets, neighbours, factors = pairs.offsets, pairs.neighbours, pairs.factors
    for i in prange(x.shape[0]):
        rhoi = density[i]
        c = mass / (rhoi * rhoi)
        sx = 0.0
        sy = 0.0
        sz = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = neighbours[k]
            f = factors[k]
            sx += f * (x[i] - x[j])
            sy += f * (y[i] - y[j])
            sz += f * (z[i] - z[j])
        dx = -c * sx - 2.0 * wall_gradient[0, i] / rhoi
        dy = -c * sy - 2.0 * wall_gradient[1, i] / rhoi
        dz = -c * sz - 2.0 * wall_gradient[2, i] / rhoi
        total = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = neighbours[k]
            f = factors[k]
            gx = f * (x[i] - x[j])
            gy = f * (y[i] - y[j])
            gz = f * (z[i] - z[j])
            total += mass * ((dx - c * gx) * gx + (dy - c * gy) * gy + (dz - c * gz) * gz)
        total += 2.0 * rhoi * (dx * wall_gradient[0, i] + dy * wall_gradient[1, i]
                               + dz * wall_gradient[2, i])
        out[i] = dt * dt * total
    return out


@njit(parallel=True, cache=True)
def density_error(predicted, rest_density):
    """Mean and largest compression ``max(rho*_i / rho0 - 1, 0)`` (summed in
    fixed blocks, as :func:`_dot`)."""
    n = predicted.shape[0]
    blocks = (n + REDUCTION_BLOCK - 1) // REDUCTION_BLOCK
    partial = np.zeros(blocks)
    top = np.zeros(blocks)
    for k in prange(blocks):
        s = 0.0
        m = 0.0
        for i in range(k * REDUCTION_BLOCK, min(n, (k + 1) * REDUCTION_BLOCK)):
            error = max(predicted[i] / rest_density - 1.0, 0.0)
            s += error
            m = max(m, error)
        partial[k] = s
        top[k] = m
    total = 0.0
    largest = 0.0
    for k in range(blocks):
        total += partial[k]
        largest = max(largest, top[k])
    return total / max(n, 1), largest
