"""Analytic motion helpers every skill builds on: predicting the ball, reaching a point, kicking to a point.

All positions are in the team frame of the player's WorldModel (we attack +x); directions handed to body
commands are relative to the body, as the server wants them.
"""
from __future__ import annotations

import bisect
import functools
import math

from il_msgs_py.messages import Dash, Kick, Turn
from il_msgs_py.server_params import ServerParams

TURN_TOLERANCE = 12.0     # degrees off the target direction at which a player dashes rather than turns


def normalize(a: float) -> float:
    return (a + 180.0) % 360.0 - 180.0


def ball_after(x: float, y: float, vx: float, vy: float, t: int, decay: float) -> tuple[float, float]:
    """Where a free ball is after t cycles (no noise): x + v (1 - decay^t) / (1 - decay)."""
    k = (1.0 - decay ** t) / (1.0 - decay)
    return x + vx * k, y + vy * k


@functools.lru_cache(maxsize=8)
def _dash_reach(params: ServerParams, effort: float, cycles: int = 120) -> tuple[float, ...]:
    """Distance covered by t full-power dashes straight ahead from rest, t = 0..cycles."""
    v = x = 0.0
    out = [0.0]
    for _ in range(cycles):
        v = min(v + effort * params.max_dash_power * params.dash_power_rate, params.player_speed_max)
        x += v
        v *= params.player_decay
        out.append(x)
    return tuple(out)


def cycles_to_reach(wm, x: float, y: float, margin: float = 0.0) -> int:
    """Cycles the player needs to get within margin of (x, y): a turn if it faces away, then dashes."""
    dist, direction = wm.relative(x, y)
    need = dist - margin
    if need <= 0:
        return 0
    turn = 1 if abs(direction) > TURN_TOLERANCE else 0
    reach = _dash_reach(wm.params, round(wm.me.effort, 2))
    return bisect.bisect_left(reach, need) + turn      # reach never decreases


def interception_point(wm, horizon: int = 60) -> tuple[float, float, int]:
    """The analytic best: the first ball position (by the model's ball velocity) the player can reach in
    time, and when (horizon at most the 120 cycles of the reach table). Falls back to where the ball stops."""
    b = wm.ball
    p = wm.params
    margin = p.kickable_distance * 0.8
    reach = _dash_reach(p, round(wm.me.effort, 2))
    for t in range(1, horizon + 1):
        bx, by = ball_after(b.x, b.y, b.vx, b.vy, t, p.ball_decay)
        # cycles_to_reach(wm, bx, by, margin) <= t, without searching the reach table for the exact count
        dist, direction = wm.relative(bx, by)
        need = dist - margin
        turn = 1 if abs(direction) > TURN_TOLERANCE else 0
        if need <= 0 or reach[t - turn] >= need:
            return bx, by, t
    bx, by = ball_after(b.x, b.y, b.vx, b.vy, horizon, p.ball_decay)
    return bx, by, horizon


def go_to(wm, x: float, y: float, tolerance: float = 0.5, power: float = 100.0):
    """One body command towards (x, y): turn to face it, else dash; None once within tolerance."""
    dist, direction = wm.relative(x, y)
    if dist <= tolerance:
        return None
    if abs(direction) > TURN_TOLERANCE and dist > 1.0:
        return Turn(_turn_moment(wm, direction))
    # close by, a dash off the body axis is cheaper than a turn
    return Dash(power, 0.0 if abs(direction) <= TURN_TOLERANCE else direction)


def face(wm, x: float, y: float):
    """Turn towards (x, y) when more than a few degrees off, else nothing."""
    _, direction = wm.relative(x, y)
    return Turn(_turn_moment(wm, direction)) if abs(direction) > 3.0 else None


def _turn_moment(wm, direction: float) -> float:
    """The moment that turns the body by `direction` given the player's speed (inertia)."""
    speed = math.hypot(wm.me.vx, wm.me.vy)
    return max(-180.0, min(180.0, direction * (1.0 + wm.params.inertia_moment * speed)))


def kick_to(wm, x: float, y: float, end_speed: float = 0.0, max_power: float = 100.0):
    """The kick that sends the ball towards (x, y) so that it arrives with about end_speed (as fast as
    possible if that is out of reach). Accounts for the ball's current velocity and the kick's efficiency
    at the ball's distance and angle from the body."""
    p = wm.params
    b = wm.ball
    dx, dy = x - b.x, y - b.y
    dist = math.hypot(dx, dy)
    speed = min(end_speed + dist * (1.0 - p.ball_decay), p.ball_speed_max)
    ax = speed * dx / max(dist, 1e-6) - b.vx
    ay = speed * dy / max(dist, 1e-6) - b.vy
    ball_dist, ball_dir = wm.ball_relative()
    eff = (1.0 - 0.25 * abs(ball_dir) / 180.0
           - 0.25 * max(ball_dist - p.player_size - p.ball_size, 0.0) / p.kickable_margin)
    power = min(math.hypot(ax, ay) / max(p.kick_power_rate * eff, 1e-6), max_power)
    direction = normalize(math.degrees(math.atan2(ay, ax)) - wm.me.body)
    return Kick(power, direction)
