"""One step of the explicit weakly compressible scheme (``method="wcsph"``),
composed from the terms of :mod:`.forces`, :mod:`.boundary` and
:mod:`.integrate`, and the loop that lands exactly on a requested time.

Each step (seed section 3.3):

1. vents emit the whole particles they owe (:mod:`.sources`);
2. the column grid is rebuilt and the particle arrays are reordered in its
   order (:mod:`landlab_lava.grids.column_grid`);
3. the state equation ``P = k (rho - rho0)``, ``k = c^2``, and the
   rheology's viscosity (or relaxation rate) give per-particle pressure and
   viscosity;
4. one interaction pass gives accelerations and density rates;
5. the step is the smallest explicit limit, cut to land on the target time;
6. symplectic Euler with exact stiff terms and collisions advances the
   particles; particles that reached an open edge leave and are counted.
"""
import math
import time as _time

import numba
import numpy as np

from ..errors import LavaFlowInstabilityError
from ..grids.column_grid import ColumnGrid
from .boundary import WALL_TABLE
from ..grids.raster_fields import particles_to_nodes
from .forces import interaction_rates
from .integrate import integrate, stable_step, step_limits
from .kernels import SMOOTHING_RATIO, kernel_second_moment
from .particles import Particles
from .pressure import state_equation
from .sources import VentEmitter
from .surface import PLANARITY, THRESHOLD, detect_surface
from .thermal import RADIATIVE, STORA1999, boundary_heat_rate

#: Steps between two surface detections; heat moves far slower than lava.
SURFACE_INTERVAL = 10
#: Below this many particles the kernels run on one thread: starting the
#: threads of a parallel loop costs more than the loop, and far more on a
#: machine whose cores are busy with other work.
SERIAL_BELOW = 1000

#: Compression ``rho / rho0 - 1`` that stops a run. Weakly compressible SPH
#: aims at ~1 %; impacts of thin, nearly inviscid sheets reach ~v/c ~ 10 %
#: transiently without harm; beyond 20 % the state equation is meaningless.
#: (Expansion is harmless: pressure is clipped at zero, see ``step``.)
MAX_COMPRESSION = 0.2
#: Default density-diffusion coefficient of delta-SPH.
DELTA = 0.1
#: Default Monaghan artificial-viscosity coefficient alpha.
ARTIFICIAL_VISCOSITY = 0.05


class WCSPHSolver:
    """The seed's explicit SPH scheme on a :class:`~landlab_lava.grids.terrain.Terrain`.

    Parameters
    ----------
    terrain : Terrain
        Ground, walls and exits.
    spacing : float
        Particle spacing (m); smoothing length ``h = 1.2 spacing``.
    rest_density : float
        Lava density at rest (kg/m3).
    rheology : landlab_lava.rheology.Rheology
        ``kind == "viscous"`` laws drive the Morris laminar operator;
        ``kind == "relaxation"`` (Stora1999) the seed's relaxation term.
    sound_speed : float
        Numerical speed of sound ``c`` (m/s); stiffness ``k = c^2``.
    vents : sequence of Vent
    gravity : float
        m/s2, along -z.
    slip_length : float
        Navier slip length of the ground and walls (m); 0 is no-slip.
    thermal : landlab_lava.Thermal or None
        Heat-transfer parameters; ``None`` keeps every temperature fixed.
    delta : float
        delta-SPH density diffusion coefficient.
    artificial_viscosity : float
        Monaghan's alpha (0 switches it off).
    """

    def __init__(self, terrain, spacing, rest_density, rheology, sound_speed,
                 vents=(), gravity=9.81, slip_length=0.0, thermal=None,
                 delta=DELTA, artificial_viscosity=ARTIFICIAL_VISCOSITY):
        self.terrain = terrain
        self.spacing = float(spacing)
        self.h = SMOOTHING_RATIO * self.spacing
        self.rest_density = float(rest_density)
        self.mass = self.rest_density * self.spacing**3
        self.rheology = rheology
        self.relaxation = rheology.kind == "relaxation"
        self.yield_stress = hasattr(rheology, "apparent_viscosity")
        if self.relaxation:
            if rheology.second_moment is None:
                rheology.second_moment = kernel_second_moment(self.h)
            rheology.density = self.rest_density
        self.sound_speed = float(sound_speed)
        self.gravity = float(gravity)
        self.slip_length = float(slip_length)
        self.delta = float(delta)
        self.artificial_viscosity = float(artificial_viscosity)
        self.thermal = thermal
        self.particles = Particles()
        self.solid = Particles()
        self.surface_age = SURFACE_INTERVAL  # steps since the last detection
        self._work = np.empty((self._SCRATCH, 0))
        self._exited = np.empty(0, dtype=bool)
        xmin, _, ymin, _ = terrain.extent
        self.column_grid = ColumnGrid(2.0 * self.h, anchor=(xmin, ymin))
        self.emitters = [VentEmitter(v, self.spacing, terrain.heights) for v in vents]
        self.time = 0.0
        self.steps = 0
        self.particle_steps = 0
        self.last_dt = math.nan
        self.last_limit = ""
        self.added_count = 0
        self.lost_count = 0
        self.solidified_count = 0
        self.wall_time = 0.0
        self.n_capped = 0

    @property
    def particle_volume(self):
        """Volume one particle stands for (m3)."""
        return self.spacing**3

    def hydrostatic_density(self, depth):
        """Density of resting lava at ``depth`` below a free surface."""
        return self.rest_density * (1.0 + self.gravity * np.asarray(depth)
                                    / self.sound_speed**2)

    def add_particles(self, x, y, z, temperature, depth=0.0):
        """Add resting particles, compressed hydrostatically for ``depth``."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        self.particles.append(x=x, y=y, z=z, temperature=temperature,
                              density=self.hydrostatic_density(depth))
        self.added_count += x.shape[0]

    def _emit(self):
        p = self.particles
        for emitter in self.emitters:
            owed = emitter.owed
            if owed > 0:
                xyz = emitter.place(owed, p.x, p.y, p.z)
                p.append(x=xyz[:, 0], y=xyz[:, 1], z=xyz[:, 2],
                         density=self.rest_density,
                         temperature=emitter.vent.temperature)

    def _material(self, temperature):
        """Per-particle viscosity (Pa s) and relaxation rate (1/s)."""
        rh = self.rheology
        self.n_capped = int(np.count_nonzero(rh.is_capped(temperature)))
        if self.relaxation:
            return rh.viscosity(temperature), rh.relaxation_rate(temperature)
        if self.yield_stress:
            # the strain rate of the previous step: yield is a slow switch
            mu = rh.apparent_viscosity(temperature, self.particles.strain_rate)
            self.n_capped = int(np.count_nonzero(mu >= rh.max_viscosity))
            return np.asarray(mu, dtype=float), np.zeros(0)
        return np.asarray(rh.viscosity(temperature), dtype=float), np.zeros(0)

    #: Per-step work arrays, kept between steps (grown, never shrunk).
    _SCRATCH = 9

    def _scratch(self, n):
        """Views of length ``n`` on the per-step work arrays: accelerations,
        density rate, mean velocity, temperature rate, pressure."""
        if self._work.shape[1] < n:
            size = max(n, 2 * self._work.shape[1])
            self._work = np.empty((self._SCRATCH, size))
            self._exited = np.empty(size, dtype=bool)
        return [row[:n] for row in self._work]

    def update_surface(self):
        """Flag the particles at the lava-air surface (``particles.is_surface``)
        with the column grid as built for this step."""
        p = self.particles
        if p.n:
            detect_surface(p.x, p.y, p.z, p.density, self.mass, self.h, self.spacing,
                           THRESHOLD, PLANARITY, *self.column_grid.arrays(),
                           *self.terrain.arrays(), WALL_TABLE, p.is_surface)
        self.surface_age = 0

    def surface_flags(self):
        """The surface flags of the particles as they are now, in their order,
        computed aside: the run's own state (its particle order, its flags
        and when it next looks for the surface) is left untouched, so that
        looking does not change the run."""
        p = self.particles
        flags = np.zeros(p.n, dtype=bool)
        if p.n:
            grid = ColumnGrid(self.column_grid.radius, anchor=self.column_grid.anchor)
            order = grid.build(p.x, p.y, p.z)
            sorted_flags = np.empty(p.n, dtype=bool)
            detect_surface(p.x[order], p.y[order], p.z[order], p.density[order],
                           self.mass, self.h, self.spacing, THRESHOLD, PLANARITY,
                           *grid.arrays(), *self.terrain.arrays(), WALL_TABLE,
                           sorted_flags)
            flags[order] = sorted_flags
        return flags

    def _solidify(self):
        """Particles below the solidus become solid: they leave the solve and
        their volume is added to the ground the liquid flows on."""
        p = self.particles
        frozen = p.temperature < self.thermal.solidus
        k = int(np.count_nonzero(frozen))
        if k == 0:
            return
        self.solid.append(x=p.x[frozen], y=p.y[frozen], z=p.z[frozen],
                          density=p.density[frozen], temperature=p.temperature[frozen])
        self.solid.is_solid[-k:] = True
        self.solid.ident[-k:] = p.ident[frozen]
        t = self.terrain
        n_nodes = t.ground.size
        added = np.zeros(n_nodes)
        scratch = [np.empty(n_nodes) for _ in range(4)]
        particles_to_nodes(p.x[frozen], p.y[frozen], p.z[frozen], p.temperature[frozen],
                           np.ones(k, dtype=bool), self.spacing, t.kind, t.x0, t.y0,
                           t.dx, t.dy, added, *scratch)
        t.ground += added.reshape(t.ground.shape)
        p.remove(frozen)
        self.solidified_count += k

    def step(self, dt_max):
        """One step of at most ``dt_max`` seconds; returns the step taken."""
        self._emit()
        p = self.particles
        n = p.n
        if n:
            order = self.column_grid.build(p.x, p.y, p.z)
            p.reorder(order)
        grid = self.column_grid
        terrain = self.terrain.arrays()
        density = p.density
        ax, ay, az, drho, mvx, mvy, mvz, dtemp, pressure = self._scratch(n)
        state_equation(density, self.rest_density, self.sound_speed**2, out=pressure)
        thermal = self.thermal
        viscosity, relaxation_rate = self._material(p.temperature)
        viscosity = np.broadcast_to(viscosity, (n,))
        conductivity = thermal.conductivity if thermal is not None else 0.0
        heat_capacity = thermal.heat_capacity if thermal is not None else 1.0
        if n:
            interaction_rates(
                p.x, p.y, p.z, p.vx, p.vy, p.vz, density, pressure, viscosity,
                p.temperature, self.mass, self.h, self.sound_speed,
                self.rest_density, self.gravity, self.delta,
                self.artificial_viscosity, self.relaxation, conductivity,
                heat_capacity, self.slip_length, self.spacing, self.yield_stress,
                *grid.arrays(), *terrain, WALL_TABLE,
                ax, ay, az, drho, mvx, mvy, mvz, dtemp, p.strain_rate)
            if thermal is not None:
                if self.surface_age >= SURFACE_INTERVAL:
                    self.update_surface()
                self.surface_age += 1
                boundary_heat_rate(
                    p.x, p.y, p.z, p.temperature, p.is_surface, self.spacing,
                    self.rest_density, thermal.heat_capacity, thermal.conductivity,
                    RADIATIVE if thermal.surface_law == "radiative" else STORA1999,
                    thermal.emissivity, thermal.convection_coefficient,
                    thermal.air_temperature, thermal.stora_coefficient,
                    thermal.ground_temperature, thermal.ground_conductivity,
                    *terrain, dtemp)
        v_max, a_max, nu_max, compression, finite = step_limits(
            p.vx, p.vy, p.vz, ax, ay, az, viscosity, density, self.rest_density)
        if self.relaxation:
            nu_max = 0.0  # integrated exactly
        kappa = conductivity / (self.rest_density * heat_capacity)
        dt, limit = stable_step(self.h, self.sound_speed, v_max, a_max, nu_max, kappa)
        if not finite:
            raise LavaFlowInstabilityError(
                "non-finite state", self.steps, self.time,
                "a particle's position, velocity or density is NaN or infinite")
        if compression > MAX_COMPRESSION:
            raise LavaFlowInstabilityError(
                "density error", self.steps, self.time,
                f"rho/rho0 - 1 reached {compression:.3g} > {MAX_COMPRESSION}: "
                "raise sound_speed (the lava is thicker or faster than it allows)")
        if v_max > self.sound_speed:
            raise LavaFlowInstabilityError(
                "speed above the sound speed", self.steps, self.time,
                f"a particle moves at {v_max:.3g} m/s, faster than the numerical sound "
                f"speed {self.sound_speed:.3g} m/s, where weakly compressible SPH no "
                f"longer holds: give sound_speed >= {10.0 * v_max:.3g} m/s")
        if dt >= dt_max * (1.0 - 1e-12):
            dt = dt_max
        elif dt > 0.5 * dt_max:
            dt = 0.5 * dt_max  # two even steps rather than a sliver
        if n:
            exited = self._exited[:n]
            integrate(
                dt, p.x, p.y, p.z, p.vx, p.vy, p.vz, density, ax, ay, az, drho,
                mvx, mvy, mvz, relaxation_rate, viscosity, self.relaxation,
                self.h, self.spacing, self.slip_length, *terrain, WALL_TABLE,
                exited)
            if thermal is not None:
                p.temperature[:] += dt * dtemp
            n_exited = int(exited.sum())
            if n_exited:
                p.remove(exited)
                self.lost_count += n_exited
            if thermal is not None:
                self._solidify()
        for emitter in self.emitters:
            emitter.erupt(self.time, self.time + dt)
        self.time += dt
        self.steps += 1
        self.particle_steps += n
        self.last_dt = dt
        self.last_limit = limit
        return dt

    def advance(self, duration, progress=None):
        """Advance exactly ``duration`` simulated seconds."""
        t_end = self.time + duration
        start = _time.perf_counter()
        threads = numba.get_num_threads()
        try:
            while t_end - self.time > 1e-12 * max(1.0, abs(t_end)):
                wanted = 1 if self.particles.n < SERIAL_BELOW else threads
                if numba.get_num_threads() != wanted:
                    numba.set_num_threads(wanted)
                self.step(t_end - self.time)
                if progress is not None:
                    progress(self)
            self.time = t_end
            self._emit()
        finally:
            numba.set_num_threads(threads)
            self.wall_time += _time.perf_counter() - start

    #: Counters and scalars that make up the solver's state with the particles.
    _STATE = ("time", "steps", "particle_steps", "last_dt", "last_limit",
              "added_count", "lost_count", "solidified_count", "wall_time",
              "n_capped", "surface_age", "sound_speed")

    def checkpoint(self):
        """The solver's state (particles, counters, ground with deposits,
        vent bookkeeping) as plain Python and NumPy objects."""
        return {
            "scalars": {name: getattr(self, name) for name in self._STATE},
            "particles": self.particles.checkpoint(),
            "solid": self.solid.checkpoint(),
            "ground": self.terrain.ground.copy(),
            "emitters": [(e.erupted_volume, e.emitted) for e in self.emitters],
        }

    def restore(self, saved):
        """Put back a state from :meth:`checkpoint` (same terrain shape, vents)."""
        if len(saved["emitters"]) != len(self.emitters):
            raise ValueError(f"vents: the checkpoint has {len(saved['emitters'])} vents, "
                             f"this run has {len(self.emitters)}")
        if saved["ground"].shape != self.terrain.ground.shape:
            raise ValueError("grid: the checkpoint was made on a grid of shape "
                             f"{saved['ground'].shape}, not {self.terrain.ground.shape}")
        for name, value in saved["scalars"].items():
            setattr(self, name, value)
        self.particles = Particles.from_checkpoint(saved["particles"])
        self.solid = Particles.from_checkpoint(saved["solid"])
        self.terrain.ground[...] = saved["ground"]
        for emitter, (volume, emitted) in zip(self.emitters, saved["emitters"]):
            emitter.erupted_volume = volume
            emitter.emitted = emitted

    @property
    def erupted_volume(self):
        """Volume the vents have erupted (m3)."""
        return sum(e.erupted_volume for e in self.emitters)

    @property
    def emitted_count(self):
        """Particles the vents have emitted."""
        return sum(e.emitted for e in self.emitters)
