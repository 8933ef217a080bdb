"""Traffic: the 2D UTM simulator (demand, access control, avoidance, separation, metrics)."""

from uamsim.traffic.simulator import TrafficResult, simulate

__all__ = ["TrafficResult", "simulate"]
