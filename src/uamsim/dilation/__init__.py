"""Dilation (the paper's Algorithm 1): UTM trajectories -> full 3D mission profiles.

Public API: :func:`load_profile`, :func:`dilate`, :class:`DilationResult`, :class:`Profile`.
"""

from uamsim.dilation.dilate import DilationResult, dilate
from uamsim.dilation.profile import Profile, load_profile, resolve_profile

__all__ = ["DilationResult", "Profile", "dilate", "load_profile", "resolve_profile"]
