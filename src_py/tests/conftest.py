import numpy as np
import pytest

from fruitpack.robot import load_gripper_params, load_robot_params


@pytest.fixture(scope="session")
def robot():
    return load_robot_params()


@pytest.fixture(scope="session")
def gripper():
    return load_gripper_params()


@pytest.fixture
def rng():
    return np.random.default_rng(0)
