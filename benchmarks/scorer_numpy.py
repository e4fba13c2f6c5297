"""The NumPy reference of the gripper collision counts (benchmark only): every point against
every box in each candidate's frame, vectorised over the points."""

import numpy as np

from fruitpack import _core


def numpy_counts(
    geometry, poses: np.ndarray, openings: np.ndarray, points: np.ndarray, target: np.ndarray
) -> np.ndarray:
    out = np.zeros((len(poses), 3), np.int64)
    pts = points.astype(np.float64)
    not_target = target == 0
    for k, (T, w) in enumerate(zip(poses, openings)):
        boxes = _core.gripper_boxes(geometry, float(w))
        q = (pts - T[:3, 3]) @ T[:3, :3]

        def inside(box, q=q):
            return np.all(np.abs(q - box.center) <= box.size / 2, axis=1)

        out[k, 0] = np.count_nonzero(inside(boxes.body[0]) | inside(boxes.body[1]))
        out[k, 1] = np.count_nonzero(inside(boxes.fingers[0]) | inside(boxes.fingers[1]))
        out[k, 2] = np.count_nonzero(inside(boxes.closing) & not_target)
    return out
