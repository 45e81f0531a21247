"""The rebuilt solver core gives the 0.1 release's answers: the state after
about 50 steps of each case in :mod:`fixtures.release_cases` (the demo
volcano, a Huppert current with each SPH method, a crusted explicit flow,
a Bingham heap and the seed's relaxation viscosity) against the fixtures the
release's own code wrote, within 1e-9 relative (bitwise where the arithmetic
is unchanged: the test prints which), regenerated only where a change
altered the answers on purpose (the list is in :mod:`fixtures.release_cases`)."""
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "fixtures"))
import release_cases  # noqa: E402

RELATIVE = 1e-9


@pytest.fixture(scope="module")
def fixture():
    return np.load(release_cases.FIXTURE)


@pytest.mark.parametrize("name", sorted(release_cases.CASES))
def test_same_answers_as_the_release(name, fixture):
    state = release_cases.run_case(name)
    assert int(state["steps"]) == int(fixture[f"{name}/steps"])
    # particles are matched by their lasting identity: their order in memory
    # (the column grid's) is no part of the answer
    mine = np.argsort(state["ident"], kind="stable")
    theirs = np.argsort(fixture[f"{name}/ident"], kind="stable")
    assert np.array_equal(state["ident"][mine], fixture[f"{name}/ident"][theirs])
    exact = True
    for key, value in state.items():
        old = fixture[f"{name}/{key}"]
        if key in release_cases.PARTICLE_VARIABLES or key == "ident":
            value, old = value[mine], old[theirs]
        assert value.shape == old.shape, key
        scale = max(float(np.nanmax(np.abs(old))) if old.size and np.isfinite(old).any()
                    else 0.0, 1e-300)
        np.testing.assert_allclose(value, old, rtol=RELATIVE, atol=RELATIVE * scale,
                                   err_msg=f"{name}: {key}")
        assert np.array_equal(np.isnan(value), np.isnan(old)), key
        exact &= bool(np.array_equal(value, old, equal_nan=True))
    print(f"{name}: {'bitwise' if exact else 'within 1e-9'}")
