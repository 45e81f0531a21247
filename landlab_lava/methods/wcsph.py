"""``method="wcsph"``: the seed's explicit weakly compressible SPH.

The algorithm, as the terms it composes (each step, after the shared
emission and column grid of :class:`~.sph.pipeline.SPHMethod`):

1. the state equation ``P = k max(rho - rho0, 0)``, ``k = c^2``
   (:func:`~.sph.terms.pressure.state_equation`);
2. the viscosity of the rheology, with the crust's strength (:mod:`.sph.material`);
3. one interaction pass (:func:`~.sph.passes.interaction_rates`) with the
   pair terms :data:`pressure <.sph.terms.pressure>`, artificial viscosity,
   delta-SPH density diffusion, the Morris laminar viscosity or the seed's
   relaxation, conduction and (for a yield strength or a crust) the strain
   rate;
4. heat through the surface and the base (:mod:`.sph.terms.surface_exchange`);
5. the explicit step: the smallest of the sound, force, viscous and
   conduction limits (:func:`~.sph.integrate.stable_step`), cut to land on
   the target time;
6. symplectic Euler with exact stiff terms and collisions
   (:func:`~.sph.integrate.integrate`).

Its stability conditions beyond the shared ones: the lava may not outrun
the numerical sound speed.
"""
from ..errors import LavaFlowInstabilityError
from .sph.bundles import PairTerms
from .sph.integrate import stable_step, step_limits
from .sph.passes import interaction_rates
from .sph.pipeline import SPHMethod
from .sph.stability import density_error_advice
from .sph.terms.pressure import state_equation

#: Default density-diffusion coefficient of delta-SPH.
DELTA = 0.1
#: Default Monaghan artificial-viscosity coefficient alpha: 0.02 since the
#: dam-break study (README, "Dam break"; ``benchmarks/dam_break.py``), 0.05
#: in the 0.1 release (its fixture cases set 0.05).
ARTIFICIAL_VISCOSITY = 0.02


class WCSPH(SPHMethod):
    """The seed's explicit scheme; see the module and
    :class:`~.sph.pipeline.SPHMethod` for the parameters.

    Parameters
    ----------
    delta : float
        delta-SPH density diffusion coefficient.
    artificial_viscosity : float
        Monaghan's alpha (0 switches it off); on a run, set
        ``lava.method.artificial_viscosity``. The default, 0.02
        (:data:`ARTIFICIAL_VISCOSITY`; 0.05 until the dam-break study of the
        README, "The explicit scheme's dissipation on a dam break"), is the
        least value that ran the issue's dam-break scene through under the
        checks; against 0.05 it halves the artificial viscosity's share of
        the lost energy (3.3 to 3.8 % of the released energy in Martin &
        Moyce's box against 5.7 to 6.3 %, 2.7 % against 5.1 % in the issue's
        scene) and moves the front by 0.02 in Z on average. The 0.1
        release used 0.05, and ``tests/methods/fixtures/release_cases.py``
        sets 0.05 on its wcsph cases to compare like with like.
    """

    name = "wcsph"
    def density_advice(self, compression, safe_step):
        # a smaller step cannot help a sound speed too low for the lava
        return density_error_advice(compression, self.sound_speed), None

    def __init__(self, *args, delta=DELTA, artificial_viscosity=ARTIFICIAL_VISCOSITY,
                 **kwargs):
        super().__init__(*args, **kwargs)
        self.delta = float(delta)
        self.artificial_viscosity = float(artificial_viscosity)
        self.pair_terms = PairTerms(
            pressure=True, artificial_viscosity=True, density_diffusion=True,
            laminar_viscosity=not self.material.relaxation,
            relaxation=self.material.relaxation,
            conduction=self.thermal is not None and self.thermal.conductivity > 0.0,
            strain=self.strain)

    def check_speed(self, v_max, safe_step):
        """Weakly compressible SPH holds only below the sound speed."""
        if v_max > self.sound_speed:
            raise LavaFlowInstabilityError(
                "speed above the sound speed", self.steps, self.time,
                f"a particle moves at {v_max:.3g} m/s, faster than the numerical sound "
                f"speed {self.sound_speed:.3g} m/s, where weakly compressible SPH no "
                f"longer holds: give sound_speed >= {10.0 * v_max:.3g} m/s", safe_step)

    def longest_adaptive_step(self):
        """The sound limit at rest (with conduction's): no lava speeds it up."""
        return stable_step(self.h, self.sound_speed, 0.0, 0.0, 0.0, self.diffusivity())[0]

    def step(self, dt_max):
        self.prepare()
        p = self.particles
        n = p.n
        rates = self.rates(n)
        pressure = self.scratch(n)[8]
        state_equation(p.density, self.rest_density, self.sound_speed**2, out=pressure)
        viscosity = self.viscosity()
        relaxation_rate = self.material.relaxation_rate(p.temperature)
        state = self.state()
        if n:
            interaction_rates(state, pressure, viscosity, self.constants(), self.pair_terms,
                              self.column_grid.bundle(), self.ground(), rates)
            self.exchange_heat(rates.temperature_rate)
        v_max, a_max, nu_max, compression, finite = step_limits(
            state, rates, viscosity, self.rest_density)
        if self.material.relaxation:
            nu_max = 0.0  # integrated exactly
        dt, limit = stable_step(self.h, self.sound_speed, v_max, a_max, nu_max,
                                self.diffusivity())
        self.check_state(v_max, compression, finite, dt)
        self.check_speed(v_max, dt)
        safe_step = dt
        dt = self.fit_step(dt, dt_max)
        self.finish(dt, rates, relaxation_rate, viscosity, limit, safe_step,
                    self.material.relaxation)
        return dt
