"""Heat-transfer parameters of a lava flow."""
import math
import numbers

SURFACE_LAWS = ("radiative", "stora1999")


class Thermal:
    """Heat-transfer parameters, SI units, temperatures in degC.

    Parameters
    ----------
    conductivity : float
        Thermal conductivity of lava (W/m/K); basalt about 1 to 2
        (Keszthelyi 1995), default 1.5.
    heat_capacity : float
        Specific heat capacity (J/kg/K), basalt melt about 1200 (Lange &
        Navrotsky 1992), default 1200.
    emissivity : float
        Of the lava surface, 0 to 1; about 0.95 for basalt (Harris 2013).
    convection_coefficient : float
        Lava-air heat transfer coefficient (W/m2/K); 5 to 70 in the field
        (Keszthelyi & Denlinger 1996), default 10.
    air_temperature, ground_temperature : float
        degC, defaults 25 and 25.
    ground_conductivity : float
        W/m/K, default 1.0 (dry soil and cold rock, 0.5 to 2).
    solidus : float
        Temperature below which lava is solid (degC); basalt about 980,
        default 980.
    surface_law : {"radiative", "stora1999"}
        ``"radiative"``: ``eps sigma (T^4 - Ta^4) + h (T - Ta)`` over the
        exposed area; ``"stora1999"``: the seed's linear law.
    stora_coefficient : float
        ``k_ext`` of the seed's linear law (W/m2/K), default 10.

    Examples
    --------
    >>> from landlab_lava import Thermal
    >>> Thermal().emissivity
    0.95
    >>> Thermal(emissivity=2.0)
    Traceback (most recent call last):
    ...
    ValueError: emissivity must be a number in [0, 1], got 2.0

    References
    ----------
    Harris, A. J. L. (2013). Thermal remote sensing of active volcanoes.
    Cambridge University Press.

    Keszthelyi, L., & Denlinger, R. (1996). The initial cooling of pahoehoe
    flow lobes. Bull. Volcanol. 58, 5-18.
    """

    def __init__(self, conductivity=1.5, heat_capacity=1200.0, emissivity=0.95,
                 convection_coefficient=10.0, air_temperature=25.0,
                 ground_temperature=25.0, ground_conductivity=1.0,
                 solidus=980.0, surface_law="radiative", stora_coefficient=10.0):
        self.conductivity = _number("conductivity", conductivity, 0.0, None, "W/m/K")
        self.heat_capacity = _number("heat_capacity", heat_capacity, 0.0, None, "J/kg/K",
                                     strict=True)
        self.emissivity = _number("emissivity", emissivity, 0.0, 1.0, "")
        self.convection_coefficient = _number(
            "convection_coefficient", convection_coefficient, 0.0, None, "W/m2/K")
        self.air_temperature = _number("air_temperature", air_temperature, -273.15,
                                       None, "degC")
        self.ground_temperature = _number("ground_temperature", ground_temperature,
                                          -273.15, None, "degC")
        self.ground_conductivity = _number("ground_conductivity", ground_conductivity,
                                           0.0, None, "W/m/K")
        self.solidus = _number("solidus", solidus, -273.15, None, "degC")
        if surface_law not in SURFACE_LAWS:
            raise ValueError(f"surface_law must be one of {', '.join(map(repr, SURFACE_LAWS))}; "
                             f"got {surface_law!r}")
        self.surface_law = surface_law
        self.stora_coefficient = _number("stora_coefficient", stora_coefficient, 0.0,
                                         None, "W/m2/K")

    def __repr__(self):
        fields = ", ".join(f"{k}={v!r}" for k, v in vars(self).items())
        return f"Thermal({fields})"


def _number(name, value, low, high, unit, strict=False):
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    value = float(value)
    if high is not None:
        if not (low <= value <= high):
            raise ValueError(f"{name} must be a number in [{low:g}, {high:g}]{unit}, got {value!r}")
    elif value < low or (strict and value == low):
        raise ValueError(f"{name} must be {'>' if strict else '>='} {low:g} {unit}, got {value!r}")
    return value
