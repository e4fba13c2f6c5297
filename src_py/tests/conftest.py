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


@pytest.fixture
def lone_apple():
    """A factory: one settled apple in the crate with the free-floating hand, at the floor's
    centre or at `xy` (world)."""
    from fruitpack.sim.world import SimWorld
    from fruitpack.workcell import crate

    def make(seed=0, xy=None):
        world = SimWorld.build("apple", 1, seed, robot="free_hand")
        adr = world.model.jnt_qposadr[world.model.body_jntadr[world.fruit_body_ids[0]]]
        lo, hi = crate().inner_bounds()
        world.data.qpos[adr : adr + 2] = (lo[:2] + hi[:2]) / 2 if xy is None else xy
        world.settle()
        return world

    return make
