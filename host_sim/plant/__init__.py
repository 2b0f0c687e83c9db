"""The emulated plant: phase-variable dynamics integrated with RK4 under a zero-order hold
(dynamics), plant files in TOML (plantfile), the disturbance d(t) and the measurement noise
(disturbance), and the plant a scenario's [plant] table names (from_scenario).
"""
