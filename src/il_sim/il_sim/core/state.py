"""The state of B independent worlds as numpy arrays, stepped together.

Frame: metres, origin at the centre spot, +x is the goal the left team attacks, +y to the left of it (a
standard right-handed frame, angles counter-clockwise in degrees). Player index p runs over the left team's
uniform numbers 1..n_left, then the right team's 1..n_right; every world of a batch has the same team sizes.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass, fields

import numpy as np

from il_msgs_py.contract import PLAY_MODES

from .params import ServerParams

PLAY_MODE = {name: i for i, name in enumerate(PLAY_MODES)}
LEFT, RIGHT = 0, 1
NARROW, NORMAL, WIDE = 0, 1, 2
VIEW_WIDTHS = ('narrow', 'normal', 'wide')
SIDE_NAMES = ('left', 'right')
COUNT_NAMES = ('kick', 'dash', 'turn', 'catch', 'move', 'turn_neck', 'change_view', 'say')
COUNT = {name: i for i, name in enumerate(COUNT_NAMES)}


@dataclass
class WorldBatch:
    """Ground truth of B worlds. Never handed to a player: percepts are computed from it."""

    n_left: int
    n_right: int
    pos: np.ndarray          # (B, P, 2) float32, player positions
    vel: np.ndarray          # (B, P, 2) float32, player velocities (after this cycle's decay)
    body: np.ndarray         # (B, P) float32, body direction, degrees in (-180, 180]
    neck: np.ndarray         # (B, P) float32, neck angle relative to the body, degrees
    stamina: np.ndarray      # (B, P) float32
    effort: np.ndarray       # (B, P) float32
    recovery: np.ndarray     # (B, P) float32
    capacity: np.ndarray     # (B, P) float32, stamina capacity left in this half
    view_width: np.ndarray   # (B, P) int8, NARROW / NORMAL / WIDE
    view_phase: np.ndarray   # (B, P) int16, cycles since the last visual percept
    counts: np.ndarray       # (B, P, len(COUNT_NAMES)) int32, commands executed, as sense_body reports
    ball_pos: np.ndarray     # (B, 2) float32
    ball_vel: np.ndarray     # (B, 2) float32
    cycle: np.ndarray        # (B,) int32, game time in cycles
    play_mode: np.ndarray    # (B,) int8, index into PLAY_MODES
    mode_cycles: np.ndarray  # (B,) int32, cycles spent in the current play mode
    score: np.ndarray        # (B, 2) int32, goals of left and right
    half: np.ndarray         # (B,) int8, 1 or 2
    last_touch: np.ndarray   # (B,) int8, side that touched the ball last, -1 for nobody yet
    goalie_holds: np.ndarray  # (B,) int8, index of the goalie holding the ball after a catch, -1 if none

    @property
    def batch(self) -> int:
        return self.pos.shape[0]

    @property
    def n_players(self) -> int:
        return self.n_left + self.n_right

    @property
    def side(self) -> np.ndarray:
        """(P,) int8: LEFT or RIGHT for each player index."""
        return np.repeat(np.array([LEFT, RIGHT], np.int8), [self.n_left, self.n_right])

    @property
    def unum(self) -> np.ndarray:
        """(P,) int8: uniform number of each player index."""
        return np.concatenate([np.arange(1, self.n_left + 1), np.arange(1, self.n_right + 1)]).astype(np.int8)

    def index(self, side: int, unum: int) -> int:
        """Player index of (side, unum); ValueError for a player that does not exist."""
        size = self.n_left if side == LEFT else self.n_right
        if not 1 <= unum <= size:
            raise ValueError(f'no player {unum} on side {SIDE_NAMES[side]} (team size {size})')
        return unum - 1 if side == LEFT else self.n_left + unum - 1

    def copy(self) -> 'WorldBatch':
        """A deep copy: the same situation can then be played out with different decisions."""
        return copy.deepcopy(self)

    def take(self, worlds) -> 'WorldBatch':
        """The worlds at the given indices (a new batch, copied), e.g. `w.take([3] * 2)` to fork world 3."""
        idx = np.asarray(worlds, dtype=np.intp)
        kw = {f.name: getattr(self, f.name) for f in fields(self)}
        return WorldBatch(**{k: (v[idx].copy() if isinstance(v, np.ndarray) else v) for k, v in kw.items()})

    @classmethod
    def new(cls, batch: int, n_left: int, n_right: int, params: ServerParams) -> 'WorldBatch':
        """B worlds before kick-off: players off the field at their benches, ball on the centre spot."""
        if not (0 <= n_left <= 11 and 0 <= n_right <= 11 and n_left + n_right > 0 and batch > 0):
            raise ValueError(f'team sizes must be 0..11 a side and batch > 0, got {n_left}, {n_right}, {batch}')
        P = n_left + n_right
        f32 = np.float32
        pos = np.zeros((batch, P, 2), f32)
        # Before anyone moves, players stand in a row outside their own touch line half, as the server does.
        half_width = params.field.pitch_width / 2
        for p in range(P):
            left = p < n_left
            k = p if left else p - n_left
            pos[:, p, 0] = -(3.0 + 3.0 * k) if left else 3.0 + 3.0 * k
            pos[:, p, 1] = -(half_width + 3.0)
        body = np.where(np.arange(P) < n_left, 0.0, 180.0).astype(f32)
        return cls(
            n_left=n_left, n_right=n_right, pos=pos,
            vel=np.zeros((batch, P, 2), f32),
            body=np.broadcast_to(body, (batch, P)).copy(),
            neck=np.zeros((batch, P), f32),
            stamina=np.full((batch, P), params.stamina_max, f32),
            effort=np.ones((batch, P), f32),
            recovery=np.ones((batch, P), f32),
            capacity=np.full((batch, P), params.stamina_capacity, f32),
            view_width=np.full((batch, P), NORMAL, np.int8),
            view_phase=np.zeros((batch, P), np.int16),
            counts=np.zeros((batch, P, len(COUNT_NAMES)), np.int32),
            ball_pos=np.zeros((batch, 2), f32),
            ball_vel=np.zeros((batch, 2), f32),
            cycle=np.zeros(batch, np.int32),
            play_mode=np.full(batch, PLAY_MODE['before_kick_off'], np.int8),
            mode_cycles=np.zeros(batch, np.int32),
            score=np.zeros((batch, 2), np.int32),
            half=np.ones(batch, np.int8),
            last_touch=np.full(batch, -1, np.int8),
            goalie_holds=np.full(batch, -1, np.int8),
        )


