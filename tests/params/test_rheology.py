"""Tests of landlab_lava.rheology: the laws, the cap, validation."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from landlab_lava.rheology import (
    VFT,
    Bingham,
    Dragoni,
    Newtonian,
    Rheology,
    Stora1999,
    as_rheology,
)

pytestmark = pytest.mark.filterwarnings("error")  # no overflow/divide warnings

T_DENSE = np.linspace(600.0, 1400.0, 4001)


def stora():
    return Stora1999(second_moment=1.5 * 2.0**2)


ALL_LAWS = {
    "newtonian": lambda: Newtonian(),
    "vft": VFT.basalt,
    "dragoni": lambda: Dragoni(),
    "bingham": lambda: Bingham(VFT.basalt(), yield_strength=lambda t: 1e3 * (1400.0 - t)),
    "stora1999": stora,
}


# --- VFT / Giordano 2008 ---------------------------------------------------


def test_vft_basalt_formula_and_literature_values():
    rh = VFT.basalt()
    for t, lit in ((1000.0, 2050.0), (1200.0, 30.7)):
        formula = 10 ** (-4.7 + 5429.7 / (t + 273.15 - 595.5))
        assert rh.viscosity(t) == pytest.approx(formula, rel=1e-12)
        assert rh.viscosity(t) == pytest.approx(lit, rel=5e-3)


def test_vft_below_c_is_capped_without_nan():
    rh = VFT.basalt(max_viscosity=1e7)
    c_degc = 595.5 - 273.15
    t = np.array([-273.15, 0.0, c_degc, c_degc + 1e-9, 400.0, 1200.0])
    mu = rh.viscosity(t)
    assert np.all(np.isfinite(mu))
    np.testing.assert_array_equal(mu[:5], 1e7)
    np.testing.assert_array_equal(rh.is_capped(t), [True] * 5 + [False])


# --- monotonicity, shapes, cap ----------------------------------------------


@pytest.mark.parametrize("name", sorted(ALL_LAWS))
def test_non_increasing_in_temperature(name):
    mu = ALL_LAWS[name]().viscosity(T_DENSE)
    assert mu.shape == T_DENSE.shape and mu.dtype == np.float64
    assert np.all(np.isfinite(mu)) and np.all(mu > 0)
    assert np.all(np.diff(mu) <= 0)


@settings(max_examples=50, deadline=None)
@given(
    a=st.floats(-10.0, 0.0),
    b=st.floats(100.0, 2e4),
    c=st.floats(0.0, 1200.0),
    mu_ref=st.floats(1e-2, 1e6),
    decay=st.floats(0.0, 0.2),
)
def test_non_increasing_random_parameters(a, b, c, mu_ref, decay):
    for rh in (VFT(a, b, c), Dragoni(mu_ref, 1100.0, decay), Stora1999(1.0, 1100.0, decay, 1.0)):
        mu = rh.viscosity(T_DENSE)
        assert np.all(np.diff(mu) <= 0), rh
        assert np.all(mu <= rh.max_viscosity)


@pytest.mark.parametrize("name", sorted(ALL_LAWS))
def test_scalar_and_shape(name):
    rh = ALL_LAWS[name]()
    assert np.ndim(rh.viscosity(1100.0)) == 0
    assert isinstance(float(rh.viscosity(1100)), float)
    t = T_DENSE[:12].reshape(3, 4)
    assert rh.viscosity(t).shape == (3, 4)
    assert rh.is_capped(t).shape == (3, 4) and rh.is_capped(t).dtype == bool
    assert rh.yield_strength(t).shape == (3, 4)
    assert rh.viscosity([1100.0, 1200.0]).shape == (2,)


@pytest.mark.parametrize(
    "rh",
    [
        VFT.basalt(max_viscosity=1e4),
        Dragoni(max_viscosity=1e4),
        Stora1999(second_moment=6.0, density=1.0, max_viscosity=1e4),
    ],
    ids=repr,
)
def test_cap_respected_and_reported(rh):
    t = np.linspace(-300.0, 1400.0, 1701)
    mu = rh.viscosity(t)
    capped = rh.is_capped(t)
    assert np.all(mu <= 1e4)
    assert capped.any() and (~capped).any()
    np.testing.assert_array_equal(mu[capped], 1e4)
    assert np.all(mu[~capped] < 1e4)
    # capped region is the cold end
    assert np.all(t[capped] < t[~capped].min())


def test_newtonian_and_yield_zero():
    rh = Newtonian(viscosity=1e4)
    np.testing.assert_array_equal(rh.viscosity(T_DENSE), 1e4)
    assert not rh.is_capped(T_DENSE).any()
    for law in (Newtonian(), VFT.basalt(), Dragoni(), stora()):
        np.testing.assert_array_equal(law.yield_strength(T_DENSE), 0.0)


def test_kind():
    assert Rheology.kind == "viscous"
    for law in (Newtonian(), VFT.basalt(), Dragoni(), Bingham(1e3, 10.0)):
        assert law.kind == "viscous"
    assert Stora1999.kind == "relaxation"


def test_dragoni_reference_and_efold():
    rh = Dragoni(viscosity_at_reference=30.7, reference_temperature=1200.0, decay=0.04)
    assert rh.viscosity(1200.0) == pytest.approx(30.7)
    assert rh.viscosity(1175.0) / rh.viscosity(1200.0) == pytest.approx(math.e)


def test_nan_temperature_propagates():
    for law in (VFT.basalt(), Dragoni(), stora()):
        assert np.isnan(law.viscosity(np.nan))
        assert not law.is_capped(np.nan)


# --- Bingham ----------------------------------------------------------------


def test_bingham_zero_strain_rate_limit():
    rh = Bingham(Newtonian(1e3), yield_strength=200.0, regularisation=50.0)
    mu0 = rh.apparent_viscosity(1100.0, 0.0)
    assert np.isfinite(mu0)
    assert mu0 == pytest.approx(1e3 + 200.0 * 50.0, rel=1e-12)
    # continuous through the switch to the series form
    for g in (1e-12, 1e-10, 1e-9, 1e-6):
        assert rh.apparent_viscosity(1100.0, g) == pytest.approx(mu0, rel=1e-4)
    # and strictly decreasing in strain rate
    g = np.logspace(-12, 6, 500)
    mu = rh.apparent_viscosity(1100.0, g)
    assert np.all(np.diff(mu) <= 0)


def test_bingham_large_strain_rate_limit():
    rh = Bingham(VFT.basalt(), yield_strength=500.0, regularisation=100.0)
    mu = rh.viscosity(1100.0)
    for g in (1.0, 10.0, 1e3, np.inf):
        expected = mu + 500.0 / g
        assert rh.apparent_viscosity(1100.0, g) == pytest.approx(expected, rel=1e-12)
    assert rh.apparent_viscosity(1100.0, -10.0) == rh.apparent_viscosity(1100.0, 10.0)


def test_bingham_cap_base_and_accessors():
    base = Newtonian(1e3, max_viscosity=1e5)
    rh = Bingham(base, yield_strength=1e4, regularisation=100.0)
    assert rh.max_viscosity == 1e5
    assert rh.apparent_viscosity(1100.0, 0.0) == 1e5
    assert rh.is_capped(1100.0, strain_rate=0.0)
    assert not rh.is_capped(1100.0)
    assert not rh.is_capped(1100.0, strain_rate=10.0)
    assert rh.viscosity(1100.0) == 1e3
    assert rh.yield_strength(1100.0) == 1e4
    assert isinstance(Bingham(2e3, 1.0).base, Newtonian)


def test_bingham_callable_yield_and_broadcasting():
    rh = Bingham(Dragoni(), yield_strength=lambda t: 10.0 * (1300.0 - t))
    t = np.array([1000.0, 1100.0, 1200.0])
    np.testing.assert_allclose(rh.yield_strength(t), [3000.0, 2000.0, 1000.0])
    assert rh.apparent_viscosity(t[:, None], np.array([0.0, 1.0])).shape == (3, 2)
    with pytest.raises(ValueError, match="yield_strength"):
        Bingham(1e3, yield_strength=lambda t: -1.0).yield_strength(1000.0)


# --- Stora1999 ----------------------------------------------------------------


def test_stora_calibration_matches_vft_ratio():
    rh = Stora1999()
    assert rh.relaxation_rate(1200.0) == pytest.approx(0.5)
    vft = VFT.basalt()
    vft_ratio = vft.viscosity(900.0) / vft.viscosity(1200.0)
    assert vft_ratio == pytest.approx(1.63e3, rel=5e-3)
    ratio = rh.relaxation_rate(900.0) / rh.relaxation_rate(1200.0)
    assert ratio == pytest.approx(vft_ratio, rel=0.03)
    # the seed's alpha = b exp(-a T)
    b = 0.5 * math.exp(0.0246 * 1200.0)
    assert rh.relaxation_rate(1000.0) == pytest.approx(b * math.exp(-0.0246 * 1000.0))


def test_stora_equivalent_viscosity():
    rh = Stora1999()
    rho = np.array([2400.0, 2500.0])
    mu = rh.equivalent_viscosity(1200.0, 6.0, rho)
    np.testing.assert_allclose(mu, 0.5 * 6.0 / 6.0 * rho)
    with pytest.raises(ValueError, match="second_moment"):
        rh.viscosity(1200.0)
    with pytest.raises(ValueError, match="second_moment"):
        rh.equivalent_viscosity(1200.0, 0.0, 2500.0)
    with pytest.raises(ValueError, match="density"):
        rh.equivalent_viscosity(1200.0, 1.0, [2500.0, -1.0])
    rh.second_moment = 6.0
    assert rh.viscosity(1200.0) == pytest.approx(0.5 * 2500.0)
    rh.density = 1000.0
    assert rh.viscosity(1200.0) == pytest.approx(0.5 * 1000.0)
    with pytest.raises(ValueError, match="second_moment"):
        rh.second_moment = -1.0


def test_stora_kernel_mean_approximates_laplacian():
    """<v> - v = (m2/6) lap v for a Gaussian kernel and a quadratic field."""
    h = 0.3
    n = 41
    x = np.linspace(-4 * h, 4 * h, n)
    dv = (x[1] - x[0]) ** 3
    X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
    r2 = X**2 + Y**2 + Z**2
    w = np.exp(-r2 / h**2) / (np.pi**1.5 * h**3)
    assert (w * dv).sum() == pytest.approx(1.0, rel=1e-3)
    m2 = (w * r2 * dv).sum()
    assert m2 == pytest.approx(1.5 * h**2, rel=1e-3)
    v = 2.0 * X**2 + 0.5 * Y**2 - Z**2 + X * Y  # lap v = 4 + 1 - 2 = 3
    assert (w * v * dv).sum() == pytest.approx(m2 / 6.0 * 3.0, rel=1e-3)


# --- validation, repr, as_rheology -------------------------------------------


@pytest.mark.parametrize(
    "make, name",
    [
        (lambda: Newtonian(viscosity=-1.0), "viscosity"),
        (lambda: Newtonian(viscosity=0.0), "viscosity"),
        (lambda: Newtonian(viscosity=np.nan), "viscosity"),
        (lambda: Newtonian(viscosity=np.inf), "viscosity"),
        (lambda: Newtonian(viscosity="1e4"), "viscosity"),
        (lambda: Newtonian(viscosity=True), "viscosity"),
        (lambda: Newtonian(viscosity=1e9), "viscosity"),
        (lambda: Newtonian(max_viscosity=0.0), "max_viscosity"),
        (lambda: VFT(np.nan, 5000.0, 500.0), "A"),
        (lambda: VFT(-4.7, -1.0, 500.0), "B"),
        (lambda: VFT(-4.7, 5000.0, -1.0), "C"),
        (lambda: VFT.basalt(max_viscosity=-1.0), "max_viscosity"),
        (lambda: Dragoni(viscosity_at_reference=0.0), "viscosity_at_reference"),
        (lambda: Dragoni(reference_temperature=-300.0), "reference_temperature"),
        (lambda: Dragoni(decay=-0.01), "decay"),
        (lambda: Bingham(-5.0, 1.0), "base"),
        (lambda: Bingham(Stora1999(), 1.0), "base"),
        (lambda: Bingham("basalt", 1.0), "base"),
        (lambda: Bingham(1e3, -1.0), "yield_strength"),
        (lambda: Bingham(1e3, np.nan), "yield_strength"),
        (lambda: Bingham(1e3, 1.0, regularisation=0.0), "regularisation"),
        (lambda: Stora1999(rate_at_reference=-0.5), "rate_at_reference"),
        (lambda: Stora1999(decay=np.inf), "decay"),
        (lambda: Stora1999(second_moment=-1.0), "second_moment"),
        (lambda: Stora1999(density=0.0), "density"),
    ],
)
def test_validation_names_parameter(make, name):
    with pytest.raises(ValueError, match=rf"^{name} must be"):
        make()


def test_validation_message_format():
    with pytest.raises(ValueError) as info:
        Newtonian(viscosity=-1.0)
    assert "viscosity must be a finite number > 0" in str(info.value)
    assert "Pa s, got -1.0" in str(info.value)


def test_repr_shows_parameters():
    assert repr(VFT.basalt()) == "VFT(A=-4.7, B=5429.7, C=595.5, max_viscosity=100000000.0)"
    for law in (Newtonian(), VFT.basalt(), Dragoni(), stora(), Bingham(VFT.basalt(), 10.0)):
        again = eval(repr(law))
        assert repr(again) == repr(law)
        np.testing.assert_array_equal(again.viscosity(T_DENSE), law.viscosity(T_DENSE))


def test_as_rheology():
    rh = VFT.basalt()
    assert as_rheology(rh) is rh
    for bad in ("basalt", 1e4, None, VFT):
        with pytest.raises(
            ValueError,
            match="rheology must be one of Newtonian, Stora1999, VFT, Dragoni, Bingham; got",
        ):
            as_rheology(bad)
