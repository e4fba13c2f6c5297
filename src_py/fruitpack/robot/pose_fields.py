"""4x4 poses to and from the fields of geometry_msgs' Pose and Transform(Stamped). Duck-typed:
nodes pass message objects in, so this stays free of ROS imports and every node converts the
same way."""

import numpy as np

from fruitpack.robot.transforms import mat_to_quat, quaternion_to_matrix


def fill_pose(pose, T: np.ndarray):
    """Writes T into a geometry_msgs/Pose (or anything with .position and .orientation) and
    returns it."""
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in np.asarray(T)[:3, 3])
    w, x, y, z = mat_to_quat(np.asarray(T)[:3, :3])
    pose.orientation.w, pose.orientation.x, pose.orientation.y, pose.orientation.z = (
        float(w),
        float(x),
        float(y),
        float(z),
    )
    return pose


def pose_matrix(pose) -> np.ndarray:
    """The 4x4 of a geometry_msgs/Pose."""
    o, p = pose.orientation, pose.position
    T = np.eye(4)
    T[:3, :3] = quaternion_to_matrix([o.x, o.y, o.z, o.w])
    T[:3, 3] = [p.x, p.y, p.z]
    return T


def transform_matrix(t) -> np.ndarray:
    """The 4x4 of a geometry_msgs/TransformStamped (or Transform)."""
    tf = getattr(t, "transform", t)
    q, p = tf.rotation, tf.translation
    T = np.eye(4)
    T[:3, :3] = quaternion_to_matrix([q.x, q.y, q.z, q.w])
    T[:3, 3] = [p.x, p.y, p.z]
    return T
