"""LavaFlow as a Landlab component: the checks Landlab makes of its own.

Mirrors landlab's ``tests/components/test_components.py`` (required and
unknown ``_info`` attributes, valid dtypes and locations, output fields
created on ``RasterModelGrid((10, 10))`` with the declared dtype, ``doc``
strings consistent with Landlab's components) plus the public contract of
DESIGN section 2.
"""
import numpy as np
import pytest
from landlab import Component, RasterModelGrid

from landlab_lava import LavaFlow

REQUIRED_ATTRS = {"doc", "mapping", "dtype", "intent", "optional", "units"}
VALID_LOCS = {"grid", "node", "link", "patch", "corner", "face", "cell"}

#: The node fields of the public contract (the project's design, section 2),
#: written out here so that the test reads nothing outside the repository.
CONTRACT_FIELDS = {
    "topographic__elevation": "m",
    "lava__thickness": "m",
    "lava_surface__temperature": "degC",
    "lava__mean_temperature": "degC",
    "lava__max_thickness": "m",
    "lava__arrival_time": "s",
    "lava_deposit__thickness": "m",
}
THICKNESSES = ("lava__thickness", "lava__max_thickness", "lava_deposit__thickness")
NAN_FIELDS = ("lava_surface__temperature", "lava__mean_temperature", "lava__arrival_time")


def make_grid(shape=(10, 10)):
    grid = RasterModelGrid(shape)
    grid.add_zeros("topographic__elevation", at="node")
    return grid


# --------------------------------------------------------------------- _info
def test_contract_fields_are_declared():
    assert {name: LavaFlow._info[name]["units"] for name in LavaFlow._info} == CONTRACT_FIELDS


@pytest.mark.parametrize("name", sorted(LavaFlow._info))
def test_info_has_exactly_the_required_keys(name):
    assert set(LavaFlow._info[name]) == REQUIRED_ATTRS


@pytest.mark.parametrize("name", sorted(LavaFlow._info))
def test_info_values_are_valid(name):
    meta = LavaFlow._info[name]
    assert meta["mapping"] == "node"
    assert meta["mapping"] in VALID_LOCS
    assert meta["intent"] in {"in", "out", "inout"}
    assert meta["dtype"] is float
    assert np.dtype(meta["dtype"]) == np.float64
    assert isinstance(meta["optional"], bool)
    assert isinstance(meta["units"], str) and meta["units"]
    assert isinstance(meta["doc"], str) and meta["doc"].strip()


def test_topographic_elevation_keeps_landlab_doc():
    meta = LavaFlow._info["topographic__elevation"]
    assert meta["doc"] == "Land surface topographic elevation"
    assert meta["intent"] in ("in", "inout")
    assert meta["optional"] is False
    assert meta["units"] == "m"


def test_docs_consistent_with_landlab_components():
    """Landlab's test_consistent_doc_names: a field shared with a Landlab
    component has the same doc string."""
    components = pytest.importorskip("landlab.components")
    for comp in components.COMPONENTS:
        for name, meta in getattr(comp, "_info", {}).items():
            if name in LavaFlow._info:
                assert LavaFlow._info[name]["doc"] == meta["doc"], (name, comp.__name__)


@pytest.mark.parametrize("name", sorted(CONTRACT_FIELDS))
def test_every_design_field_is_declared(name):
    fields = CONTRACT_FIELDS
    assert name in fields
    assert name in LavaFlow._info
    assert LavaFlow._info[name]["units"] == fields[name]


def test_no_undeclared_contract_fields():
    assert set(LavaFlow._info) == set(CONTRACT_FIELDS)


def test_class_attributes():
    assert issubclass(LavaFlow, Component)
    assert LavaFlow._name == "LavaFlow"
    assert LavaFlow.name == "LavaFlow"
    assert LavaFlow._unit_agnostic is False
    assert LavaFlow.unit_agnostic is False
    assert "Stora" in LavaFlow._cite_as
    assert "1999" in LavaFlow._cite_as
    assert LavaFlow.cite_as == LavaFlow._cite_as


# ------------------------------------------------------- landlab classmethods
def test_landlab_classmethods():
    assert LavaFlow.input_var_names == ("topographic__elevation",)
    outputs = set(LavaFlow.output_var_names)
    assert outputs == set(CONTRACT_FIELDS)  # topographic__elevation is inout
    for name in LavaFlow._info:
        assert LavaFlow.var_units(name) == LavaFlow._info[name]["units"]
        assert LavaFlow.var_loc(name) == "node"
        assert LavaFlow.var_type(name) is float
        assert LavaFlow.var_definition(name) == LavaFlow._info[name]["doc"]
    assert dict(LavaFlow.var_mapping) == {name: "node" for name in LavaFlow._info}
    assert dict(LavaFlow.units) == {n: m["units"] for n, m in LavaFlow._info.items()}
    assert LavaFlow.optional_var_names == ()
    LavaFlow.var_help("lava__thickness")  # prints; must not raise


# ------------------------------------------------------------- construction
def test_construct_on_landlab_test_grid_creates_outputs():
    """What landlab's test_component_output_fields does: add the input fields
    as zeros on ``RasterModelGrid((10, 10))``, construct, check outputs."""
    grid = RasterModelGrid((10, 10))
    for name, meta in LavaFlow._info.items():
        if meta["intent"].startswith("in"):
            grid.add_zeros(name, at=LavaFlow.var_loc(name), dtype=LavaFlow.var_type(name))
    lava = LavaFlow(grid)
    for name, meta in LavaFlow._info.items():
        if meta["intent"].endswith("out") and not meta["optional"]:
            at = meta["mapping"]
            assert name in grid[at], name
            field = grid[at][name]
            assert field.dtype == meta["dtype"], name
            assert field.shape == (grid.number_of_nodes,)
    assert lava.grid is grid
    assert lava.time == 0.0
    assert lava.stats["n_particles"] == 0


def test_initial_output_values():
    grid = make_grid()
    LavaFlow(grid)
    for name in THICKNESSES:
        assert np.all(grid.at_node[name] == 0.0), name
    for name in NAN_FIELDS:
        assert np.all(np.isnan(grid.at_node[name])), name
    assert np.all(grid.at_node["topographic__elevation"] == 0.0)


def test_elevation_field_is_not_replaced():
    grid = make_grid()
    z = grid.at_node["topographic__elevation"]
    LavaFlow(grid)
    assert grid.at_node["topographic__elevation"] is z


def test_existing_output_fields_are_reused():
    """Landlab's initialize_output_fields leaves existing fields alone; the
    component then sets its initial values."""
    grid = make_grid()
    grid.add_ones("lava__thickness", at="node")
    LavaFlow(grid)
    assert grid.at_node["lava__thickness"].dtype == np.float64
    assert np.all(grid.at_node["lava__thickness"] == 0.0)


def test_construct_twice_on_one_grid():
    grid = make_grid()
    LavaFlow(grid)
    LavaFlow(grid)
    for name in CONTRACT_FIELDS:
        assert name in grid.at_node


def test_run_one_step_without_lava_keeps_initial_values():
    grid = make_grid()
    lava = LavaFlow(grid)
    lava.run_one_step(1.0)
    assert lava.time == pytest.approx(1.0)
    for name in THICKNESSES:
        assert np.all(grid.at_node[name] == 0.0), name
    for name in NAN_FIELDS:
        assert np.all(np.isnan(grid.at_node[name])), name
