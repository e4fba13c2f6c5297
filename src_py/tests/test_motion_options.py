"""MotionOptions from fruitpack.yaml through the core's one list of configured fields
(fruitpack::forEachConfiguredField), which the planner node's parameter-server loader reads too."""

import copy

import pytest

from fruitpack import _core
from fruitpack.config import load_config
from fruitpack.motion import motion_options
from fruitpack.workcell import load_workcell

# fruitpack.yaml's motion keys that are not MotionOptions fields: the clearance height is
# derived from the first, the loop scales its trajectories by the second.
NOT_OPTIONS = {"clearance_above_rim", "velocity_scaling"}


def test_every_configured_field_is_in_the_yaml_and_every_yaml_key_is_read():
    yaml_keys = set(load_config()["motion"])
    names = set(_core.MotionOptions.configured_names())
    assert names <= yaml_keys, names - yaml_keys
    assert yaml_keys - names == NOT_OPTIONS


def test_options_carry_the_yaml_values_and_the_derived_clearance():
    cfg = copy.deepcopy(load_config())
    cfg["motion"]["dispose_horizon"] = [50, 110, 190]
    cfg["motion"]["line_tolerance"] = 0.004
    cfg["motion"]["clearance_above_rim"] = 0.05
    o = motion_options(cfg)
    assert o.dispose_horizon == [50, 110, 190] and o.line_tolerance == 0.004
    assert o.as_dict() == {k: cfg["motion"][k] for k in _core.MotionOptions.configured_names()}
    crate = load_workcell()["crate"]
    rim = crate["floor_thickness"] + crate["inner_size"][2]
    assert o.clearance_height == pytest.approx(rim + 0.05, abs=1e-12)


def test_update_refuses_an_unknown_key_or_a_wrong_type_and_keeps_the_rest():
    o = _core.MotionOptions()
    with pytest.raises(KeyError, match="retime_speed"):
        o.update({"retime_speed": 0.5})
    with pytest.raises(TypeError, match="escape_knots"):
        o.update({"escape_knots": 2.5})
    with pytest.raises(TypeError, match="grasp_horizon"):
        o.grasp_horizon = "40,100"
    with pytest.raises(TypeError, match="escape_knots"):
        o.update({"dt": 0.04, "escape_knots": 2.5})  # all or nothing: dt is not taken either
    fresh = _core.MotionOptions()
    assert o.escape_knots == fresh.escape_knots and o.grasp_horizon == fresh.grasp_horizon and o.dt == fresh.dt
