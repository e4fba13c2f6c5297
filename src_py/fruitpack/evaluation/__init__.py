"""Measuring the runtime parts in the simulation, apart from the runtime: grasp labels and
trials (MuJoCo), and the held-out evaluations of grasps, segmentation and next-best-view behind
`fruitpack eval-*`. The runtime packages (robot, vision, nbv, grasping, loop) never import it."""
