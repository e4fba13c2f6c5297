"""Frames for `fruitpack detect-grasps --bag`: a colour image of a bag (record.launch's; the last
by default, after the scene has settled)
with an aligned depth image and camera_info of the same stamp, and the camera's pose in world
from the bag's own TF at that stamp."""

import numpy as np
import rosbag
import rospy
import tf2_ros
from geometry_msgs.msg import Quaternion, Transform, TransformStamped, Vector3

from fruitpack.grasping.offline import Frames
from fruitpack.robot.pose_fields import transform_matrix
from fruitpack.vision.image_codec import decode_image

COLOUR, DEPTH, INFO = "camera/color/image_raw", "camera/aligned_depth_to_color/image_raw", "camera/color/camera_info"


def _topic(name: str, topics) -> str | None:
    """The bag's topic that ends with the cell's relative name (any namespace)."""
    return next((t for t in topics if t.rstrip("/").endswith(name)), None)


def read_bag_frames(path, index: int = -1, world_frame: str = "world") -> Frames:
    """The index-th complete frame (colour, depth and camera_info of one stamp; -1: the last),
    ValueError why not."""
    with rosbag.Bag(str(path)) as bag:
        topics = bag.get_type_and_topic_info().topics
        colour_t, depth_t, info_t = (_topic(n, topics) for n in (COLOUR, DEPTH, INFO))
        missing = [n for n, t in ((COLOUR, colour_t), (DEPTH, depth_t), (INFO, info_t)) if t is None]
        if missing:
            raise ValueError(f"{path}: no {', '.join(missing)} in the bag (record:=true records them)")
        tf = tf2_ros.BufferCore(rospy.Duration(3600.0))
        depths, info, colours = {}, None, []
        for topic, msg, _ in bag.read_messages(topics=[colour_t, depth_t, info_t, "/tf", "/tf_static"]):
            if topic in ("/tf", "/tf_static"):
                for t in msg.transforms:
                    # rosbag gives its own generated classes; tf2 wants geometry_msgs'
                    t = TransformStamped(
                        header=t.header,
                        child_frame_id=t.child_frame_id,
                        transform=Transform(
                            translation=Vector3(
                                t.transform.translation.x, t.transform.translation.y, t.transform.translation.z
                            ),
                            rotation=Quaternion(
                                t.transform.rotation.x,
                                t.transform.rotation.y,
                                t.transform.rotation.z,
                                t.transform.rotation.w,
                            ),
                        ),
                    )
                    if topic == "/tf_static":
                        tf.set_transform_static(t, "bag")
                    else:
                        tf.set_transform(t, "bag")
            elif topic == depth_t:
                depths[msg.header.stamp] = msg
            elif topic == info_t:
                info = msg
            else:
                colours.append(msg)
    pairs = [(c, depths[c.header.stamp]) for c in colours if c.header.stamp in depths]
    if not -len(pairs) <= index < len(pairs) or info is None:
        raise ValueError(
            f"{path}: {len(pairs)} colour images with a depth image of the same stamp (frame {index} asked)"
        )
    colour, depth = pairs[index]
    rgb, why = decode_image(colour.encoding, colour.width, colour.height, colour.step, colour.data, ("rgb8", "bgr8"))
    if rgb is None:
        raise ValueError(f"{path}: colour image: {why}")
    d, why = decode_image(depth.encoding, depth.width, depth.height, depth.step, depth.data, ("16UC1", "32FC1"))
    if d is None:
        raise ValueError(f"{path}: depth image: {why}")
    metres = d.astype(np.float32)  # decode_image gives metres for 16UC1 (mm) and 32FC1 alike
    try:
        T = transform_matrix(tf.lookup_transform_core(world_frame, colour.header.frame_id, colour.header.stamp))
    except (tf2_ros.LookupException, tf2_ros.ExtrapolationException, tf2_ros.ConnectivityException) as err:
        raise ValueError(f"{path}: no {world_frame} -> {colour.header.frame_id} in the bag's TF: {err}") from None
    K = np.asarray(info.K, float).reshape(3, 3)
    return Frames(np.ascontiguousarray(rgb[..., ::-1]), metres, K, T)  # decode_image gives RGB
