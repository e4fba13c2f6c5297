#!/usr/bin/env python3
"""rostest: the grid detector on the sim's wrist camera over the empty tray: all 18 cells,
within 5 mm of the truth in world, all free; malformed images are dropped."""

import time
import unittest

import numpy as np
import rospy
import rostest
from geometry_msgs.msg import PoseArray
from sensor_msgs.msg import Image
from std_msgs.msg import String

from fruitpack.motion import make_motion_planner
from fruitpack.robot import load_robot_params
from fruitpack.workcell import tray, view_pose
from fruitpack_ros.sim_arm import place_arm


def wait_for(topic, msg_type, timeout=60.0):
    return rospy.wait_for_message(topic, msg_type, timeout=timeout)


class GridNodeTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_grid_detector_node")
        plan = make_motion_planner().viewpoint(load_robot_params().ready_pose, view_pose("tray"))
        assert plan["feasible"], plan["reason"]
        at_view = place_arm(plan["states"][-1])
        # The status is latched: wait until the detector has answered an image taken at the tray view.
        deadline = time.monotonic() + 60.0
        while wait_for("/grid_generator/result", Image).header.stamp < at_view:
            assert time.monotonic() < deadline, "no grid result from an image taken after the move"

    def test_1_cells_in_world_within_5_mm_and_all_free(self):
        self.assertEqual(wait_for("/grid_generator/status", String).data, "ok")
        cells = wait_for("/grid_generator/Posearray_pub", PoseArray)
        t = tray()
        self.assertEqual(len(cells.poses), len(t.fruit_cells()))
        self.assertEqual(cells.header.frame_id, "camera_color_optical_frame")
        free = wait_for("/grid_generator/free_cells_world", PoseArray)
        self.assertEqual(free.header.frame_id, "world")
        self.assertEqual(len(free.poses), len(t.fruit_cells()))  # the tray is empty
        truth = np.array([t.cell_center_world(r, c) for r, c in t.fruit_cells()])
        got = np.array([[p.position.x, p.position.y, p.position.z] for p in free.poses])
        err = np.linalg.norm(got - truth, axis=1)
        rospy.loginfo("grid in world: mean %.2f mm, max %.2f mm", 1000 * err.mean(), 1000 * err.max())
        self.assertLess(err.max(), 0.005)
        grid = wait_for("/grid_generator/disposability_grid", Image)
        self.assertEqual((grid.height, grid.width, grid.encoding), (t.rows, t.cols, "mono8"))
        self.assertEqual(sum(1 for b in grid.data if b == 255), len(t.fruit_cells()))

    def test_2_malformed_colour_images_are_dropped(self):
        pub = rospy.Publisher("/camera/color/image_raw", Image, queue_size=1)
        time.sleep(1.0)
        for enc, w, h in (("mono8", 640, 480), ("rgb8", 0, 0), ("rgb8", 10, 10)):
            pub.publish(Image(encoding=enc, width=w, height=h, step=w * 3, data=bytes(w * h)))
            time.sleep(0.2)
        self.assertEqual(len(wait_for("/grid_generator/Posearray_pub", PoseArray).poses), len(tray().fruit_cells()))


if __name__ == "__main__":
    rostest.rosrun("fruitpack_perception", "grid_detector_node", GridNodeTest)
