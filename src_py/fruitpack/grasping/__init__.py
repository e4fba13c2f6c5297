"""Grasp candidates (SPEC convention: panda_hand_tcp poses, +z approach, +y closing), their
collision scoring and selection (thesis 3.3), and the generators behind one registry."""
