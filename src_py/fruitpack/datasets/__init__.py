"""Training data generated in the simulation (seeds from 1,000,000 up, SPEC)."""

TRAINING_SEED_START = 1_000_000
GRASP_SEED_START = TRAINING_SEED_START + 200_000  # the YOLO data uses 1,000,000 to 1,199,999
DEFECT_SEED_START = TRAINING_SEED_START + 600_000  # the grasp data from 1,200,000 stays below 1,600,000
