"""Poses to and from message fields (the nodes' one conversion), on stand-ins for the messages."""

from types import SimpleNamespace as NS

import numpy as np

from fruitpack.robot.pose_fields import fill_pose, pose_matrix, transform_matrix
from fruitpack.robot.transforms import rot_x, rot_z


def blank_pose():
    return NS(position=NS(x=0.0, y=0.0, z=0.0), orientation=NS(x=0.0, y=0.0, z=0.0, w=1.0))


def test_a_pose_survives_the_round_trip_through_message_fields():
    T = np.eye(4)
    T[:3, :3] = rot_z(2.5) @ rot_x(-1.1)
    T[:3, 3] = [0.4, -0.26, 0.31]
    p = fill_pose(blank_pose(), T)
    assert isinstance(p.position.x, float)
    assert np.allclose(pose_matrix(p), T, atol=1e-12)
    q = p.orientation
    assert abs(np.linalg.norm([q.x, q.y, q.z, q.w]) - 1.0) < 1e-12
    t = NS(transform=NS(translation=p.position, rotation=p.orientation))
    assert np.allclose(transform_matrix(t), T, atol=1e-12)
    assert np.allclose(transform_matrix(t.transform), T, atol=1e-12)
