"""Training of the shipped models (data from the simulation, seeds from 1,000,000 up)."""
