"""The simulator's parameters: the server model's numbers (shared with the players) and its noise switches."""
from __future__ import annotations

from dataclasses import dataclass

from il_msgs_py.server_params import ServerParams

__all__ = ['ServerParams', 'NoiseConfig']


@dataclass(frozen=True)
class NoiseConfig:
    """Which noise sources are on; every one is on in a real match, tests switch them off one by one."""

    motion: bool = True   # ball_rand / player_rand added to every moving object's velocity
    kick: bool = True     # kick_rand on the kicked ball's acceleration
    turn: bool = True     # player_rand on the turn moment
    vision: bool = True   # quantised distances, rounded directions, random identity loss

    @classmethod
    def off(cls) -> "NoiseConfig":
        return cls(motion=False, kick=False, turn=False, vision=False)
