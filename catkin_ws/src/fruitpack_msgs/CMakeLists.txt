cmake_minimum_required(VERSION 3.16)
project(fruitpack_msgs)

find_package(catkin REQUIRED COMPONENTS actionlib_msgs geometry_msgs message_generation sensor_msgs std_msgs)

add_message_files(FILES ControllerStatus.msg FrankaErrors.msg FrankaState.msg GraspEpsilon.msg InstanceSegmentation.msg JointPlan.msg SimFruit.msg SimFruitArray.msg SimStatus.msg)
add_service_files(FILES DetectGrasps.srv FuseViews.srv GradeFruit.srv NextBestView.srv PlanTrajectory.srv SaveCalibration.srv ScoreGrasps.srv Segment.srv SimFault.srv SimReset.srv SimSetJointPositions.srv)
add_action_files(FILES ErrorRecovery.action ExecutePlan.action Grasp.action Homing.action Move.action Stop.action)
generate_messages(DEPENDENCIES actionlib_msgs geometry_msgs sensor_msgs std_msgs)

catkin_package(CATKIN_DEPENDS actionlib_msgs geometry_msgs message_runtime sensor_msgs std_msgs)
