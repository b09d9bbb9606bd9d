"""cagepipe: caging-based grasping with a one-actuator hand, as a reproducible pipeline."""

__version__ = "0.1.0"
