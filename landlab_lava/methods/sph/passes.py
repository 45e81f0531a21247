"""The interaction pass: every pairwise SPH term in one gather loop.

Each term is a small inline function in its own module of :mod:`.terms`
(:mod:`~.terms.pressure`, :mod:`~.terms.density`, :mod:`~.terms.viscosity`,
:mod:`~.terms.conduction`), tested alone against a NumPy reference; this
loop composes the ones a method names in its
:data:`~landlab_lava.methods.sph.bundles.PairTerms`, so that the neighbours
are visited once per step (through the column grid's one neighbour walk,
:func:`~landlab_lava.grids.column_grid.column_window`).

For each particle ``i`` (in parallel, no write races: each thread writes only
its own particle) the loop visits its neighbours once through the column
grid and accumulates, with ``F = (dW/dr)/r`` (:mod:`.kernels`),
``x_ij = x_i - x_j``, ``v_ij = v_i - v_j`` and ``V_j = m / rho_j``:

- **pressure** (Stora et al. 1999, eq. 2; Desbrun & Gascuel 1996):
  ``a_i -= sum_j m (P_i / rho_i^2 + P_j / rho_j^2) F x_ij``, with the state
  equation ``P = k (rho - rho0)`` evaluated by the caller;
- **continuity** (density rate): ``drho_i = sum_j m (v_ij . x_ij) F``;
- **density diffusion** (delta-SPH, Molteni & Colagrossi 2009, with the
  hydrostatic correction of Fourtakas et al. 2019):
  ``drho_i += -2 delta h c sum_j V_j (rho_j - rho_i - rho0 g (z_i - z_j) / k) F``,
  which removes the checkerboard pressure noise of weakly compressible SPH
  without disturbing a resting, hydrostatically compressed pool;
- **artificial viscosity** (Monaghan 1992), on approaching pairs only:
  ``a_i -= sum_j m Pi_ij F x_ij`` with ``Pi_ij = -alpha h c (v_ij . x_ij) /
  (rho_ij (r^2 + 0.01 h^2))``; it damps the sound waves of the weakly
  compressible model (an added kinematic viscosity of about
  ``alpha h c / 10``), which nearly inviscid flows need to stay stable;
- **laminar viscosity** (Morris et al. 1997), for viscous rheologies:
  ``a_i += sum_j m (mu_i + mu_j) / (rho_i rho_j) F r^2 / (r^2 + 0.01 h^2) v_ij``;
- **heat conduction** (Brookshaw 1985; Cleary & Monaghan 1999), for a
  uniform conductivity ``k``: ``dT_i/dt = 2 k / (rho_i c_p) sum_j V_j
  (T_i - T_j) F r^2 / (r^2 + 0.01 h^2)``. One pass, antisymmetric in
  ``i, j`` (heat is conserved to rounding), and with a compact stencil;
  the seed's two-pass gradient-of-gradient form doubles the stencil and
  decouples odd and even particles;
- **kernel mean velocity**, for the seed's relaxation viscosity
  (Stora et al. 1999, section 2.3): ``<v>_i = sum_j V_j W_ij v_j /
  sum_j V_j W_ij`` (self included, Shepard-normalised so that a free surface
  is not dragged toward rest);

- **strain rate** ``|D| = sqrt(2 D:D)`` from the SPH velocity gradient
  ``grad v_i = sum_j V_j (v_j - v_i) (x) grad W_ij`` plus the ground's
  share, for yield-strength rheologies; with ``terms.strain_correction``
  the gradient is corrected for the kernel's missing share,
  ``grad v_i M_i^-1`` with ``M_i = sum_j V_j x_ij (x) (-F x_ij)`` plus the
  ground's ``-B n n - T (I - n n)`` (Bonet & Lok 1999, :func:`corrected_gradient`),
  which is exact for a linear velocity field at a free surface and by the
  ground, where the plain sum reads a surface particle's shear at half and
  a particle alone on the ground at 0.45 of its linear shear;

then the ground and wall pressure terms of :mod:`.ground` (over the planes of
:func:`~.ground.boundary_planes`) and gravity.
The wall's density rate ``rho_i (v_i . n) A`` is added by the integrator
with the *new* velocity, which makes the particle-wall "spring" symplectic
(with the old velocity a lone particle on the ground gains energy every
bounce).

References
----------
Brookshaw, L. (1985). A method of calculating radiative heat diffusion in
particle simulations. Proc. Astron. Soc. Aust. 6, 207-210.

Bonet, J., & Lok, T.-S. L. (1999). Variational and momentum preservation
aspects of smooth particle hydrodynamic formulations. Comput. Methods Appl.
Mech. Engrg. 180, 97-115.

Cleary, P. W., & Monaghan, J. J. (1999). Conduction modelling using
smoothed particle hydrodynamics. J. Comput. Phys. 148, 227-264.

Molteni, D., & Colagrossi, A. (2009). A simple procedure to improve the
pressure evaluation in hydrodynamic context using the SPH. Comput. Phys.
Commun. 180, 861-872.

Fourtakas, G., Dominguez, J. M., Vacondio, R., & Rogers, B. D. (2019). Local
uniform stencil (LUST) boundary condition for arbitrary 3-D boundaries in
parallel smoothed particle hydrodynamics (SPH) models. Comput. Fluids 190,
346-361.

Morris, J. P., Fox, P. J., & Zhu, Y. (1997). Modeling low Reynolds number
incompressible flows using SPH. J. Comput. Phys. 136, 214-226.
"""
import math

from numba import njit, prange, uint64

from ...grids.column_grid import column_coordinates, column_span, column_window
from .ground import N_PLANES, boundary_planes, wall_functions
from .kernels import wendland_f, wendland_w
from .terms.conduction import conduction_pair
from .terms.density import continuity_rate, density_diffusion_rate
from .terms.pressure import pressure_acceleration
from .terms.viscosity import artificial_acceleration, laminar_acceleration


@njit(cache=True, inline="always")
def _add_outer(g, a, b):
    """The 3 x 3 matrix ``g`` (a 9-tuple, row by row) plus the outer product
    ``a b^T`` (``a``, ``b`` 3-tuples)."""
    gxx, gxy, gxz, gyx, gyy, gyz, gzx, gzy, gzz = g
    ax, ay, az = a
    bx, by, bz = b
    return (gxx + ax * bx, gxy + ax * by, gxz + ax * bz,
            gyx + ay * bx, gyy + ay * by, gyz + ay * bz,
            gzx + az * bx, gzy + az * by, gzz + az * bz)


#: Smallest determinant of the correction matrix ``M`` (1 for a full
#: neighbourhood) at which :func:`corrected_gradient` inverts it: below,
#: a particle has too few neighbours in too few directions to correct.
MIN_CORRECTION_DETERMINANT = 1e-2


@njit(cache=True, inline="always")
def _add_symmetric_outer(m, a, w):
    """The symmetric 3 x 3 matrix ``m`` (a 6-tuple ``xx, yy, zz, xy, xz,
    yz``) plus ``w a a^T`` (``a`` a 3-tuple)."""
    mxx, myy, mzz, mxy, mxz, myz = m
    ax, ay, az = a
    return (mxx + w * ax * ax, myy + w * ay * ay, mzz + w * az * az,
            mxy + w * ax * ay, mxz + w * ax * az, myz + w * ay * az)


@njit(cache=True, inline="always")
def corrected_gradient(g, m):
    """``G M^-1``: the velocity gradient ``g`` (a 9-tuple, row by row)
    corrected by the symmetric matrix ``m`` (a 6-tuple ``xx, yy, zz, xy,
    xz, yz``; Bonet & Lok 1999), or ``g`` itself where ``det M`` is below
    :data:`MIN_CORRECTION_DETERMINANT`.

    ``G = sum_j V_j (v_j - v_i) (x) F x_ij`` reads ``L M`` for a linear
    field ``v = L x``, ``M = sum_j V_j x_ij (x) (-F x_ij)`` (the identity for
    a full neighbourhood), so ``G M^-1 = L`` wherever ``M`` is invertible.
    """
    gxx, gxy, gxz, gyx, gyy, gyz, gzx, gzy, gzz = g
    mxx, myy, mzz, mxy, mxz, myz = m
    # the adjugate of the symmetric M, then its determinant
    cxx = myy * mzz - myz * myz
    cyy = mxx * mzz - mxz * mxz
    czz = mxx * myy - mxy * mxy
    cxy = mxz * myz - mxy * mzz
    cxz = mxy * myz - mxz * myy
    cyz = mxy * mxz - mxx * myz
    det = mxx * cxx + mxy * cxy + mxz * cxz
    if not det >= MIN_CORRECTION_DETERMINANT:
        return g
    u = 1.0 / det
    ixx, iyy, izz, ixy, ixz, iyz = cxx * u, cyy * u, czz * u, cxy * u, cxz * u, cyz * u
    return (gxx * ixx + gxy * ixy + gxz * ixz, gxx * ixy + gxy * iyy + gxz * iyz,
            gxx * ixz + gxy * iyz + gxz * izz,
            gyx * ixx + gyy * ixy + gyz * ixz, gyx * ixy + gyy * iyy + gyz * iyz,
            gyx * ixz + gyy * iyz + gyz * izz,
            gzx * ixx + gzy * ixy + gzz * ixz, gzx * ixy + gzy * iyy + gzz * iyz,
            gzx * ixz + gzy * iyz + gzz * izz)


@njit(cache=True, inline="always")
def _plane_acceleration(pressure_over_rho, g_dot_n, a_fun, b_fun, t_fun):
    """Normal part of the wall acceleration, and the tangential factor."""
    return -2.0 * pressure_over_rho * a_fun + b_fun * g_dot_n, t_fun


@njit(parallel=True, cache=True)
def interaction_rates(state, pressure, viscosity, constants, terms, columns, ground, rates):
    """Accelerations, density rates, kernel mean velocities, temperature and
    strain rates (see module) of the terms ``terms`` names.

    Parameters
    ----------
    state : State
        Particle arrays in the column grid's sorted order.
    pressure, viscosity : ndarray
        Per-particle pressure (Pa) and viscosity (Pa s).
    constants : Constants
    terms : PairTerms
    columns : Columns
    ground : Ground
    rates : Rates
        Overwritten (``mean_v*`` only with ``terms.relaxation``,
        ``strain_rate`` only with ``terms.strain``).
    """
    x, y, z = state.x, state.y, state.z
    vx, vy, vz = state.vx, state.vy, state.vz
    density = state.density
    temperature = state.temperature
    # (every array is taken out of its tuple before the loop: numba's
    # parallel loops drop stores into an array reached through a tuple's
    # attribute, and each read of one counts a reference)
    accel_x, accel_y, accel_z = rates.ax, rates.ay, rates.az
    density_rate = rates.density_rate
    mean_vx, mean_vy, mean_vz = rates.mean_vx, rates.mean_vy, rates.mean_vz
    temperature_rate = rates.temperature_rate
    strain_rate = rates.strain_rate
    mass = constants.mass
    h = constants.h
    sound_speed = constants.sound_speed
    gravity = constants.gravity
    n = x.shape[0]
    support2 = 4.0 * h * h
    eta2 = 0.01 * h * h
    stiffness = sound_speed * sound_speed
    diffusion = 2.0 * constants.delta * h * sound_speed
    alpha = constants.alpha
    rest_density = constants.rest_density
    w_self = wendland_w(0.0, h)
    base, column_start, cell_start = columns.base, columns.column_start, columns.cell_start
    height, kind, table = ground.height, ground.kind, ground.table
    for i in prange(n):
        xi = x[i]
        yi = y[i]
        zi = z[i]
        vxi = vx[i]
        vyi = vy[i]
        vzi = vz[i]
        rhoi = density[i]
        p_term = pressure[i] / (rhoi * rhoi)
        mui = viscosity[i]
        ax = 0.0
        ay = 0.0
        az = 0.0
        drho = 0.0
        dtemp = 0.0
        ti = temperature[i]
        # velocity gradient G_ab = d v_a / d x_b (for the strain rate)
        gxx = 0.0
        gxy = 0.0
        gxz = 0.0
        gyx = 0.0
        gyy = 0.0
        gyz = 0.0
        gzx = 0.0
        gzy = 0.0
        gzz = 0.0
        # the correction matrix M (symmetric: xx, yy, zz, xy, xz, yz)
        mxx = myy = mzz = mxy = mxz = myz = 0.0
        vol_i = mass / rhoi
        sw = vol_i * w_self
        swx = sw * vxi
        swy = sw * vyi
        swz = sw * vzi
        tx, ty = column_coordinates(xi, yi, columns)
        i_index = uint64(i)
        jx0, jx1, jy0, jy1 = column_window(tx, ty, columns)
        for jy in range(jy0, jy1):
            for jx in range(jx0, jx1):
                start, stop = column_span(tx, ty, zi, jx, jy, columns.ncx, columns.cell_size,
                                          base, column_start, cell_start)
                # unsigned indices: no negative-index wraparound on the loads
                # (measured 13 % of the pass)
                for j in range(uint64(start), uint64(stop)):
                    if j == i_index:
                        continue
                    dx = xi - x[j]
                    dy = yi - y[j]
                    dz = zi - z[j]
                    r2 = dx * dx + dy * dy + dz * dz
                    if r2 >= support2:
                        continue
                    r = math.sqrt(r2)
                    f = wendland_f(r, h)
                    rhoj = density[j]
                    vol_j = mass / rhoj
                    dvx = vxi - vx[j]
                    dvy = vyi - vy[j]
                    dvz = vzi - vz[j]
                    px = py = pz = 0.0
                    qx = qy = qz = 0.0
                    if terms.pressure:
                        px, py, pz = pressure_acceleration(mass, p_term, pressure[j], rhoj,
                                                           f, dx, dy, dz)
                    if terms.artificial_viscosity:
                        qx, qy, qz = artificial_acceleration(
                            mass, alpha, h, sound_speed, rhoi, rhoj, f, r2, eta2,
                            (dvx, dvy, dvz), (dx, dy, dz))
                    ax += px + qx
                    ay += py + qy
                    az += pz + qz
                    drho += continuity_rate(mass, dvx, dvy, dvz, f, dx, dy, dz)
                    if terms.density_diffusion:
                        drho += density_diffusion_rate(diffusion, vol_j, rhoi, rhoj,
                                                       rest_density * gravity * dz / stiffness, f)
                    if terms.conduction:
                        dtemp += conduction_pair(vol_j, ti, temperature[j], f, r2, eta2)
                    if terms.strain:
                        # grad v = sum V_j (v_j - v_i) (x) F x_ij
                        vf = -vol_j * f
                        (gxx, gxy, gxz, gyx, gyy, gyz, gzx, gzy, gzz) = _add_outer(
                            (gxx, gxy, gxz, gyx, gyy, gyz, gzx, gzy, gzz),
                            (vf * dvx, vf * dvy, vf * dvz), (dx, dy, dz))
                        if terms.strain_correction:
                            (mxx, myy, mzz, mxy, mxz, myz) = _add_symmetric_outer(
                                (mxx, myy, mzz, mxy, mxz, myz), (dx, dy, dz), vf)
                    if terms.relaxation:
                        w = vol_j * wendland_w(r, h)
                        sw += w
                        swx += w * vx[j]
                        swy += w * vy[j]
                        swz += w * vz[j]
                    if terms.laminar_viscosity:
                        lx, ly, lz = laminar_acceleration(
                            mass, mui, viscosity[j], rhoi, rhoj, f, r2, eta2,
                            dvx, dvy, dvz)
                        ax += lx
                        ay += ly
                        az += lz

        # the ground below and the walls: the missing half-space's pressure
        # and its share of gravity (semi-analytical wall, see .ground)
        planes = boundary_planes(xi, yi, zi, ground, height, kind)
        for k in range(N_PLANES):
            d, gnx, gny, gnz = planes[k]
            fa, fb, ft = wall_functions(d, h, table)
            if fa == 0.0:
                continue
            g_dot_n = -gravity * gnz
            normal, tang = _plane_acceleration(pressure[i] / rhoi, g_dot_n, fa, fb, ft)
            # tangential part of gravity: g - (g.n) n
            ax += normal * gnx + tang * (-g_dot_n * gnx)
            ay += normal * gny + tang * (-g_dot_n * gny)
            az += normal * gnz + tang * (-gravity - g_dot_n * gnz)
            if terms.strain and k == 0:
                # the ground's share: its Navier-slip velocity, v_w - v_i =
                # -v_t s / (d + slip), gives -v_t (x) n B / (d + slip)
                vn = vxi * gnx + vyi * gny + vzi * gnz
                c = -fb / (max(d, 0.5 * constants.spacing) + constants.slip_length)
                (gxx, gxy, gxz, gyx, gyy, gyz, gzx, gzy, gzz) = _add_outer(
                    (gxx, gxy, gxz, gyx, gyy, gyz, gzx, gzy, gzz),
                    (c * (vxi - vn * gnx), c * (vyi - vn * gny), c * (vzi - vn * gnz)),
                    (gnx, gny, gnz))
                if terms.strain_correction:
                    # the hidden half-space's share of M: -B n n - T (I - n n)
                    (mxx, myy, mzz, mxy, mxz, myz) = _add_symmetric_outer(
                        (mxx - ft, myy - ft, mzz - ft, mxy, mxz, myz),
                        (gnx, gny, gnz), ft - fb)

        accel_x[i] = ax
        accel_y[i] = ay
        accel_z[i] = az - gravity
        density_rate[i] = drho
        temperature_rate[i] = (2.0 * constants.conductivity * dtemp
                                     / (rhoi * constants.heat_capacity))
        if terms.strain:
            if terms.strain_correction:
                (gxx, gxy, gxz, gyx, gyy, gyz, gzx, gzy, gzz) = corrected_gradient(
                    (gxx, gxy, gxz, gyx, gyy, gyz, gzx, gzy, gzz),
                    (mxx, myy, mzz, mxy, mxz, myz))
            # |D| = sqrt(2 D:D), D the symmetric part of G
            dxy = 0.5 * (gxy + gyx)
            dxz = 0.5 * (gxz + gzx)
            dyz = 0.5 * (gyz + gzy)
            strain_rate[i] = math.sqrt(2.0 * (gxx * gxx + gyy * gyy + gzz * gzz)
                                             + 4.0 * (dxy * dxy + dxz * dxz + dyz * dyz))
        if terms.relaxation:
            mean_vx[i] = swx / sw
            mean_vy[i] = swy / sw
            mean_vz[i] = swz / sw
