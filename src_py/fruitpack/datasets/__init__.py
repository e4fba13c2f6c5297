"""Training data generated in the simulation (seeds from 1,000,000 up, SPEC)."""

TRAINING_SEED_START = 1_000_000
