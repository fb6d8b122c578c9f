"""Scenario simulation: the physics models driven through lift scenarios, sampled by sensor
models into a :class:`~hoist_estimator.simulation.recording.Recording` (arrays, SI units,
float seconds). ROS-free; :mod:`hoist_estimator.io.recording_bag` writes a recording to a bag.
"""

__all__ = ["recording", "sensors", "schedule", "crane_ops", "scenarios", "friction_study"]
