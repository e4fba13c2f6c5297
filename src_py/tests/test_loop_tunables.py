"""The operator's tunables of a running loop (fruitpack.loop.tunables) on fruitpack.yaml's
settings: read, applied onto a copy, refused out of range with every reason."""

import pytest

from fruitpack.config import grip_for, load_config
from fruitpack.loop.settings import LoopSettings
from fruitpack.loop.tunables import TUNABLES, changes, retuned, tunables
from fruitpack.robot.params import load_gripper_params

GRIPPER = load_gripper_params()
LIMITS = (GRIPPER.finger_force_max, GRIPPER.finger_speed_max)


@pytest.fixture(scope="module")
def settings():
    return LoopSettings.from_config({"fruit": "banana"})


def test_the_tunables_read_the_settings_of_the_fruit_in_the_crate(settings):
    t = tunables(settings)
    assert set(t) == set(TUNABLES)
    assert (t["grip_force"], t["grip_speed"]) == (settings.grip_force, settings.grip_speed) == grip_for("banana")
    assert t["min_grasp_score"] == settings.rules.min_grasp_score == load_config()["loop"]["min_grasp_score"]
    assert t["velocity_scaling"] == 1.0


def test_retuned_applies_onto_a_copy_and_names_what_changed(settings):
    new = retuned(settings, {"velocity_scaling": 0.5, "min_grasp_score": 0.45, "grip_force": 8.0}, *LIMITS)
    assert new.velocity_scaling == 0.5 and new.rules.min_grasp_score == 0.45 and new.grip_force == 8.0
    assert new.rules.max_placed == settings.rules.max_placed and new.views == settings.views
    assert settings.velocity_scaling == 1.0 and settings.rules.min_grasp_score == 0.3  # the original stays
    assert changes(settings, new) == "velocity_scaling 1 -> 0.5, grip_force 6 -> 8, min_grasp_score 0.3 -> 0.45"
    assert changes(new, new) == ""


@pytest.mark.parametrize(
    "values, named",
    [
        ({"velocity_scaling": 0.0}, ["velocity_scaling 0"]),
        ({"grip_force": 80.0, "grip_speed": 0.2}, ["grip_force 80", "grip_speed 0.2"]),
        ({"min_grasp_score": float("nan")}, ["min_grasp_score nan"]),
        ({"release_gap": -0.001, "stop_force": -1.0}, ["release_gap -0.001", "stop_force -1"]),
    ],
)
def test_out_of_range_values_are_refused_naming_each(settings, values, named):
    with pytest.raises(ValueError) as err:
        retuned(settings, values, *LIMITS)
    for n in named:
        assert n in str(err.value)


def test_an_unknown_name_is_refused(settings):
    with pytest.raises(ValueError, match="not a loop tunable: grasp_force"):
        retuned(settings, {"grasp_force": 10.0}, *LIMITS)


def test_step_mode_slows_every_motion_to_the_step_velocity_scaling():
    from fruitpack.loop.settings import LoopSettings

    plain = LoopSettings.from_config()
    step = LoopSettings.from_config({"step_mode": True})
    assert not plain.step_mode and step.step_mode
    assert step.velocity_scaling == min(plain.velocity_scaling, 0.25)
    assert LoopSettings.from_config({"step_mode": True, "velocity_scaling": 0.1}).velocity_scaling == 0.1
    with pytest.raises(ValueError, match="step_velocity_scaling"):
        LoopSettings.from_config({"step_mode": True, "step_velocity_scaling": 2.0})
