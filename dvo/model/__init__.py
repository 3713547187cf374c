"""The network of "Deep Visual Odometry with Adaptive Memory": encoder, Tracking, Remembering, Refining."""

from dvo.model.losses import multiscale_epe, vo_loss
from dvo.model.network import AdaptiveMemoryVO, Mode, VOOutput
from dvo.model.streaming import StreamingVO

__all__ = ["AdaptiveMemoryVO", "Mode", "StreamingVO", "VOOutput", "multiscale_epe", "vo_loss"]
