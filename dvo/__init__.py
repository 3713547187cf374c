"""dvo: Deep Visual Odometry with Adaptive Memory, reference implementation and training platform."""

__version__ = "0.1.0"
