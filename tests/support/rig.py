"""Shared settings for rig-graph tests."""

# The ideal post: the paper's road step is a true step (no actuator limits in the way).
IDEAL_POST = {"velocity_limit_mps": 100.0, "acceleration_limit_mps2": 1e5, "interlock_velocity_mps": 100.0,
              "stroke_limit_m": 0.5, "interlock_stroke_m": 0.5}
