"""Hand-eye calibration of the wrist camera (thesis 3.1: easy_handeye, Tsai-Lenz): the ArUco
board, the sample set and its checks, OpenCV's solvers, and the calibration YAML."""
