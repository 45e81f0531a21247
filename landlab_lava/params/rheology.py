"""Viscosity and yield-strength laws of temperature for lava.

Each law is a small object with the same face:

- ``viscosity(T)``: dynamic viscosity in Pa s of temperature ``T`` in degrees
  Celsius, capped at ``max_viscosity``;
- ``yield_strength(T)``: yield strength in Pa (zero for laws without one);
- ``is_capped(T)``: True where the cap applies, so callers can report it;
- ``kind``: ``"viscous"`` for laws that give a physical viscosity, used by the
  laminar operator of Morris, Fox & Zhu (1997), or ``"relaxation"`` for the
  seed's velocity relaxation (:class:`Stora1999`).

The cap
-------
Cooling lava stiffens by many orders of magnitude, and a VFT law diverges at
``T[K] = C``. Every law therefore returns ``min(mu(T), max_viscosity)``
(default 1e8 Pa s). Beyond that value the flow is effectively at rest on the
time scales of a simulation, and an explicit viscous step ``dt < C h^2 / nu``
would be useless anyway. Where a law is undefined (VFT at ``T[K] <= C``) it
returns the cap too: no warnings, no NaN. NaN temperatures give NaN.

All functions are pure NumPy and accept scalars or arrays; a scalar input
gives a NumPy scalar (``numpy.float64``), an array gives an array of the same
shape.

References
----------
Dragoni, M. (1989). A dynamical model of lava flows cooling by radiation.
Bulletin of Volcanology, 51, 88-95.

Giordano, D., Russell, J. K. & Dingwell, D. B. (2008). Viscosity of magmatic
liquids: a model. Earth and Planetary Science Letters, 271, 123-134.

Morris, J. P., Fox, P. J. & Zhu, Y. (1997). Modeling low Reynolds number
incompressible flows using SPH. Journal of Computational Physics, 136,
214-226.

Papanastasiou, T. C. (1987). Flows of materials with yield. Journal of
Rheology, 31, 385-404.

Stora, D., Agliati, P.-O., Cani, M.-P., Neyret, F. & Gascuel, J.-D. (1999).
Animating lava flows. Proceedings of Graphics Interface '99, 203-210.
"""

import numbers

import numpy as np

from .checks import check_number

__all__ = [
    "Rheology",
    "Newtonian",
    "VFT",
    "Dragoni",
    "Bingham",
    "Stora1999",
    "as_rheology",
]

KELVIN = 273.15
"""Offset from degrees Celsius to kelvin."""


def _temperature(temperature):
    return np.asarray(temperature, dtype=np.float64)


class Rheology:
    """Base class of the rheology laws.

    Subclasses implement ``_raw_viscosity(T)``, the uncapped law (``inf``
    where it is undefined or overflows); the base class caps it.

    Parameters
    ----------
    max_viscosity : float, optional
        Cap on the dynamic viscosity in Pa s (> 0, default 1e8).

    Attributes
    ----------
    kind : str
        ``"viscous"`` (a physical viscosity for the laminar operator) or
        ``"relaxation"`` (the seed's relaxation toward the neighbours' mean).
    """

    kind = "viscous"

    def __init__(self, max_viscosity=1e8):
        self.max_viscosity = check_number("max_viscosity", max_viscosity, "Pa s", low=0, strict=True)

    def _raw_viscosity(self, temperature):  # pragma: no cover - abstract
        raise NotImplementedError

    def _raw(self, temperature):
        with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
            return self._raw_viscosity(_temperature(temperature))

    def viscosity(self, temperature):
        """Dynamic viscosity in Pa s at ``temperature`` (degC), capped at
        ``max_viscosity``."""
        return np.minimum(self._raw(temperature), self.max_viscosity)[()]

    def is_capped(self, temperature):
        """True where the law exceeds ``max_viscosity`` (or is undefined)."""
        return (self._raw(temperature) > self.max_viscosity)[()]

    def yield_strength(self, temperature):
        """Yield strength in Pa at ``temperature`` (degC); zero here."""
        return np.zeros_like(_temperature(temperature))[()]

    def _params(self):
        return {}

    #: The law's name in :func:`rheology_from_spec`.
    law = None

    def spec(self):
        """The law as plain data: ``rheology_from_spec(law.spec())`` rebuilds it."""
        return {"law": self.law, **self._params(), "max_viscosity": self.max_viscosity}

    def __repr__(self):
        params = dict(self._params())
        params["max_viscosity"] = self.max_viscosity
        args = ", ".join(f"{k}={v!r}" for k, v in params.items())
        return f"{type(self).__name__}({args})"


class Newtonian(Rheology):
    """Constant viscosity.

    Parameters
    ----------
    viscosity : float, optional
        Dynamic viscosity in Pa s (> 0 and <= ``max_viscosity``; default 1e4).
    max_viscosity : float, optional
        Cap in Pa s (default 1e8).

    Examples
    --------
    >>> rh = Newtonian(viscosity=1e4)
    >>> rh.viscosity([900.0, 1200.0])
    array([10000., 10000.])
    >>> rh
    Newtonian(viscosity=10000.0, max_viscosity=100000000.0)
    """

    law = "newtonian"

    def __init__(self, viscosity=1e4, max_viscosity=1e8):
        super().__init__(max_viscosity)
        self._viscosity = check_number("viscosity", viscosity, "Pa s", low=0, strict=True, high=self.max_viscosity)

    def _raw_viscosity(self, temperature):
        return np.full_like(temperature, self._viscosity)

    def _params(self):
        return {"viscosity": self._viscosity}


class VFT(Rheology):
    """Vogel-Fulcher-Tammann law, ``log10(mu) = A + B / (T[K] - C)``.

    ``T[K] = T + 273.15`` with ``T`` in degC, ``mu`` in Pa s. The law is
    undefined at and below ``T[K] = C``; it returns ``max_viscosity`` there.

    Parameters
    ----------
    A : float
        Pre-exponential term, log10 of Pa s (finite).
    B : float
        Pseudo-activation term in K (> 0).
    C : float
        VFT temperature in K (>= 0).
    max_viscosity : float, optional
        Cap in Pa s (default 1e8).

    Examples
    --------
    >>> rh = VFT.basalt()
    >>> print(f"{rh.viscosity(1000.0):.4g} {rh.viscosity(1200.0):.3g}")
    2054 30.7
    >>> rh.viscosity([300.0])    # below C = 595.5 K: the cap
    array([1.e+08])
    """

    law = "vft"

    def __init__(self, A, B, C, max_viscosity=1e8):
        super().__init__(max_viscosity)
        self.A = check_number("A", A, "(log10 Pa s)")
        self.B = check_number("B", B, "K", low=0, strict=True)
        self.C = check_number("C", C, "K", low=0)

    @classmethod
    def basalt(cls, max_viscosity=1e8):
        """Anhydrous basalt melt of Giordano, Russell & Dingwell (2008).

        ``A = -4.7``, ``B = 5429.7 K``, ``C = 595.5 K``: about 2050 Pa s at
        1000 degC and 30.7 Pa s at 1200 degC.
        """
        return cls(A=-4.7, B=5429.7, C=595.5, max_viscosity=max_viscosity)

    def _raw_viscosity(self, temperature):
        dt = temperature + KELVIN - self.C
        mu = 10.0 ** (self.A + self.B / dt)
        return np.where(dt <= 0, np.inf, mu)  # NaN stays NaN

    def _params(self):
        return {"A": self.A, "B": self.B, "C": self.C}


class Dragoni(Rheology):
    """Exponential law of Dragoni (1989), ``mu = mu_ref exp(b (T_ref - T))``.

    Parameters
    ----------
    viscosity_at_reference : float, optional
        ``mu_ref`` in Pa s at the reference temperature (> 0; default 30.7,
        the Giordano et al. 2008 basalt at 1200 degC).
    reference_temperature : float, optional
        ``T_ref`` in degC (> -273.15; default 1200).
    decay : float, optional
        ``b`` in 1/K (>= 0; default 0.04). Values of order 0.01 to 0.1 1/K are
        used for basaltic lavas; about 0.04 1/K is common for Etnean basalt in
        thermo-rheological flow models. With the default, viscosity grows
        e-fold every 25 K of cooling.
    max_viscosity : float, optional
        Cap in Pa s (default 1e8).

    Examples
    --------
    >>> rh = Dragoni()
    >>> print(f"{rh.viscosity(1200.0):.3g} {rh.viscosity(1000.0):.3g}")
    30.7 9.15e+04
    """

    law = "dragoni"

    def __init__(
        self,
        viscosity_at_reference=30.7,
        reference_temperature=1200.0,
        decay=0.04,
        max_viscosity=1e8,
    ):
        super().__init__(max_viscosity)
        self.viscosity_at_reference = check_number("viscosity_at_reference", viscosity_at_reference, "Pa s", low=0, strict=True)
        self.reference_temperature = check_number("reference_temperature", reference_temperature, "degC", low=-KELVIN, strict=True)
        self.decay = check_number("decay", decay, "1/K", low=0)

    def _raw_viscosity(self, temperature):
        return self.viscosity_at_reference * np.exp(
            self.decay * (self.reference_temperature - temperature)
        )

    def _params(self):
        return {
            "viscosity_at_reference": self.viscosity_at_reference,
            "reference_temperature": self.reference_temperature,
            "decay": self.decay,
        }


class Bingham(Rheology):
    """Bingham plastic with Papanastasiou (1987) regularisation.

    The apparent viscosity at strain rate ``gdot`` (1/s) is::

        mu_app = mu(T) + tau_y(T) (1 - exp(-m gdot)) / gdot

    which tends to ``mu + tau_y m`` as ``gdot -> 0`` (finite, evaluated
    without division by zero) and to ``mu + tau_y / gdot`` for
    ``m gdot >> 1``. It is capped at the base law's ``max_viscosity``.

    Parameters
    ----------
    base : Rheology or float
        The viscous law ``mu(T)``: a :class:`Newtonian`, :class:`VFT` or
        :class:`Dragoni`, or a number (then ``Newtonian(base)``).
    yield_strength : float or callable
        ``tau_y`` in Pa (>= 0), or a function of temperature (degC) returning
        it.
    regularisation : float, optional
        Papanastasiou exponent ``m`` in s (> 0; default 100).

    Examples
    --------
    >>> rh = Bingham(1e3, yield_strength=100.0, regularisation=10.0)
    >>> rh.apparent_viscosity(1100.0, [0.0, 1.0, 1e3]).round(1)  # mu + tau_y m at 0
    array([2000. , 1100. , 1000.1])
    >>> float(rh.yield_strength(1100.0)), float(rh.viscosity(1100.0))
    (100.0, 1000.0)
    """

    def __init__(self, base, yield_strength, regularisation=100.0):
        if isinstance(base, numbers.Real) and not isinstance(base, (bool, np.bool_)):
            base = Newtonian(check_number("base", base, "Pa s", low=0, strict=True))
        if not isinstance(base, (Newtonian, VFT, Dragoni)):
            raise ValueError(
                "base must be a Newtonian, VFT or Dragoni rheology or a number "
                f"> 0 Pa s, got {base!r}"
            )
        self.base = base
        if not callable(yield_strength):
            yield_strength = check_number("yield_strength", yield_strength, "Pa", low=0)
        self._yield_strength = yield_strength
        self.regularisation = check_number("regularisation", regularisation, "s", low=0, strict=True)

    @property
    def max_viscosity(self):
        """The base law's cap in Pa s."""
        return self.base.max_viscosity

    def viscosity(self, temperature):
        """The base (plastic) viscosity ``mu(T)`` in Pa s."""
        return self.base.viscosity(temperature)

    def is_capped(self, temperature, strain_rate=None):
        """True where the cap applies: to ``mu(T)``, or with ``strain_rate``
        to the apparent viscosity."""
        if strain_rate is None:
            return self.base.is_capped(temperature)
        return self._apparent(temperature, strain_rate) > self.max_viscosity

    def yield_strength(self, temperature):
        """Yield strength ``tau_y(T)`` in Pa."""
        t = _temperature(temperature)
        if callable(self._yield_strength):
            tau = np.asarray(self._yield_strength(t), dtype=np.float64)
            if not np.all(np.isfinite(tau) & (tau >= 0)):
                raise ValueError(
                    "yield_strength(temperature) must return finite numbers "
                    f">= 0 Pa, got {tau!r}"
                )
            return np.broadcast_to(tau, t.shape).copy()[()]
        return np.full_like(t, self._yield_strength)[()]

    def _apparent(self, temperature, strain_rate):
        t, gdot = np.broadcast_arrays(_temperature(temperature), np.abs(_temperature(strain_rate)))
        x = self.regularisation * gdot
        small = x < 1e-8
        safe = np.where(small, 1.0, x)
        # (1 - exp(-m g)) / g = m * (-expm1(-x) / x), with x = m g
        phi = np.where(small, 1.0 - 0.5 * x, -np.expm1(-safe) / safe)
        return self.base._raw(t) + self.yield_strength(t) * self.regularisation * phi

    def apparent_viscosity(self, temperature, strain_rate):
        """Regularised apparent viscosity in Pa s, capped at ``max_viscosity``.

        Parameters
        ----------
        temperature : array_like
            Temperature in degC.
        strain_rate : array_like
            Strain-rate magnitude ``gdot`` in 1/s (its absolute value is used);
            broadcast against ``temperature``.
        """
        return np.minimum(self._apparent(temperature, strain_rate), self.max_viscosity)[()]

    law = "bingham"

    def spec(self):
        if callable(self._yield_strength):
            raise ValueError("rheology.yield_strength is a Python function, which a "
                             "checkpoint cannot hold: give a number (Pa)")
        return {"law": "bingham", "base": self.base.spec(),
                "yield_strength": self._yield_strength,
                "regularisation": self.regularisation}

    def __repr__(self):
        return (
            f"Bingham(base={self.base!r}, yield_strength={self._yield_strength!r}, "
            f"regularisation={self.regularisation!r})"
        )


class Stora1999(Rheology):
    """The seed's relaxation viscosity (Stora et al. 1999).

    The SPH term pulls a particle's velocity toward the kernel-weighted mean
    of its neighbours' velocities, ``dv/dt = alpha(T) (<v> - v)``, with
    ``alpha = b exp(-a T)``. The constants printed in the paper (``a = 220``,
    ``b = 0.5``) are garbled and unitless, so they are calibrated here::

        alpha(T) = rate_at_reference * exp(-decay (T - reference_temperature))

    in 1/s, i.e. ``a = decay`` and ``b = rate_at_reference *
    exp(decay * reference_temperature)`` (about 3.3e12 1/s with the
    defaults). The default ``decay = 0.0246 1/K`` makes
    ``alpha(900) / alpha(1200) = exp(0.0246 * 300) = 1.60e3``, close to the
    ratio of the Giordano et al. (2008) basalt VFT viscosities at those
    temperatures, 1.63e3 (1.8 % apart; the exact match would be 0.02466 1/K).

    Equivalent viscosity: for a normalised, isotropic 3D kernel the kernel
    mean is ``<v> = v + (m2 / 6) lap(v) + O(h^4)`` with
    ``m2 = integral of W(r) r^2 dV``, so the relaxation is a Laplacian
    viscosity with kinematic viscosity ``nu = alpha m2 / 6`` (m2/s) and
    dynamic viscosity ``mu = rho nu`` (Pa s). See
    :meth:`equivalent_viscosity`.

    Parameters
    ----------
    rate_at_reference : float, optional
        ``alpha`` in 1/s at the reference temperature (> 0; default 0.5).
    reference_temperature : float, optional
        In degC (> -273.15; default 1200).
    decay : float, optional
        ``a`` in 1/K (>= 0; default 0.0246).
    second_moment : float or None, optional
        Kernel second moment ``m2`` in m2 (> 0), used by :meth:`viscosity`.
        The solver sets it from its kernel; while it is None,
        :meth:`viscosity` raises ValueError.
    density : float, optional
        Density in kg/m3 (> 0; default 2500) used by :meth:`viscosity`; the
        solver sets it to the flow's density.
    max_viscosity : float, optional
        Cap in Pa s (default 1e8).

    Examples
    --------
    >>> rh = Stora1999()
    >>> print(f"{rh.relaxation_rate(1200.0):.3g} {rh.relaxation_rate(900.0):.4g}")
    0.5 801.8
    >>> h = 2.0                   # Gaussian kernel exp(-r^2/h^2): m2 = 1.5 h^2
    >>> print(f"{rh.equivalent_viscosity(1200.0, 1.5 * h**2, 2500.0):.4g}")
    1250
    >>> rh.second_moment = 1.5 * h**2
    >>> print(f"{rh.viscosity(1200.0):.4g}")
    1250
    """

    law = "stora1999"

    kind = "relaxation"

    def __init__(
        self,
        rate_at_reference=0.5,
        reference_temperature=1200.0,
        decay=0.0246,
        second_moment=None,
        density=2500.0,
        max_viscosity=1e8,
    ):
        super().__init__(max_viscosity)
        self.rate_at_reference = check_number("rate_at_reference", rate_at_reference, "1/s", low=0, strict=True)
        self.reference_temperature = check_number("reference_temperature", reference_temperature, "degC", low=-KELVIN, strict=True)
        self.decay = check_number("decay", decay, "1/K", low=0)
        self.second_moment = second_moment
        self.density = density

    @property
    def second_moment(self):
        """Kernel second moment ``m2`` in m2, or None until the solver sets it."""
        return self._second_moment

    @second_moment.setter
    def second_moment(self, value):
        if value is not None:
            value = check_number("second_moment", value, "m2", low=0, strict=True)
        self._second_moment = value

    @property
    def density(self):
        """Density in kg/m3 used by :meth:`viscosity`."""
        return self._density

    @density.setter
    def density(self, value):
        self._density = check_number("density", value, "kg/m3", low=0, strict=True)

    def relaxation_rate(self, temperature):
        """Relaxation rate ``alpha(T)`` in 1/s at ``temperature`` (degC)."""
        with np.errstate(over="ignore"):
            return (
                self.rate_at_reference
                * np.exp(-self.decay * (_temperature(temperature) - self.reference_temperature))
            )[()]

    def equivalent_viscosity(self, temperature, second_moment, density):
        """Dynamic viscosity ``rho alpha m2 / 6`` in Pa s, capped.

        Parameters
        ----------
        temperature : array_like
            Temperature in degC.
        second_moment : float
            Kernel second moment ``m2 = integral of W r^2 dV`` in m2 (> 0).
        density : array_like
            Density in kg/m3 (> 0), broadcast against ``temperature``.
        """
        return np.minimum(
            self._equivalent(temperature, second_moment, density), self.max_viscosity
        )[()]

    def _equivalent(self, temperature, second_moment, density):
        m2 = check_number("second_moment", second_moment, "m2", low=0, strict=True)
        rho = np.asarray(density, dtype=np.float64)
        if not np.all(np.isfinite(rho) & (rho > 0)):
            raise ValueError(f"density must be finite numbers > 0 kg/m3, got {density!r}")
        with np.errstate(over="ignore", invalid="ignore"):
            return rho * np.asarray(self.relaxation_rate(temperature)) * (m2 / 6.0)

    def _raw_viscosity(self, temperature):
        if self.second_moment is None:
            raise ValueError(
                "Stora1999.viscosity needs second_moment (the kernel's integral of "
                "W r^2 dV, in m2); the solver sets it, or pass second_moment= or "
                "use equivalent_viscosity(temperature, second_moment, density)"
            )
        return self._equivalent(temperature, self.second_moment, self.density)

    def _params(self):
        return {
            "rate_at_reference": self.rate_at_reference,
            "reference_temperature": self.reference_temperature,
            "decay": self.decay,
            "second_moment": self.second_moment,
            "density": self.density,
        }


def as_rheology(obj):
    """Return ``obj`` if it is a :class:`Rheology`, else raise ValueError.

    Examples
    --------
    >>> as_rheology(Newtonian()) is not None
    True
    >>> as_rheology("basalt")
    Traceback (most recent call last):
    ...
    ValueError: rheology must be one of Newtonian, Stora1999, VFT, Dragoni, Bingham; got 'basalt'
    """
    if isinstance(obj, Rheology):
        return obj
    raise ValueError(
        f"rheology must be one of Newtonian, Stora1999, VFT, Dragoni, Bingham; got {obj!r}"
    )


#: Names of the laws for :func:`rheology_from_spec`.
LAWS = ("newtonian", "vft", "vft_basalt", "dragoni", "bingham", "stora1999")


def rheology_from_spec(spec):
    """A rheology from a plain description (a scene file, a BMI YAML file).

    ``spec`` is a :class:`Rheology` (returned as is), a law name, or a dict
    with the key ``law`` and the law's parameters; a Bingham law takes its
    base law as a nested spec under ``base``.

    Examples
    --------
    >>> rheology_from_spec({"law": "newtonian", "viscosity": 100.0})
    Newtonian(viscosity=100.0, max_viscosity=100000000.0)
    >>> rheology_from_spec("vft_basalt").viscosity(1200.0) > 30.0
    np.True_
    >>> rheology_from_spec({"law": "glass"})
    Traceback (most recent call last):
    ...
    ValueError: rheology law must be one of newtonian, vft, vft_basalt, dragoni, bingham, stora1999; got 'glass'
    """
    if isinstance(spec, Rheology):
        return spec
    if isinstance(spec, str):
        spec = {"law": spec}
    if not isinstance(spec, dict) or "law" not in spec:
        raise ValueError(f"rheology must be a Rheology, a law name or a dict with 'law'; "
                         f"got {spec!r}")
    params = dict(spec)
    law = params.pop("law")
    if law not in LAWS:
        raise ValueError(f"rheology law must be one of {', '.join(LAWS)}; got {law!r}")
    try:
        if law == "newtonian":
            return Newtonian(**params)
        if law == "vft":
            return VFT(**params)
        if law == "vft_basalt":
            return VFT.basalt(**params)
        if law == "dragoni":
            return Dragoni(**params)
        if law == "stora1999":
            return Stora1999(**params)
        base = rheology_from_spec(params.pop("base", "newtonian"))
        return Bingham(base, **params)
    except TypeError as error:
        raise ValueError(f"rheology {law}: {error}") from None
