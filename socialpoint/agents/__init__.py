"""Learning: schema memory, developmental controller and policies.

Nothing in this package imports pybullet: agents see only their observations.
"""
