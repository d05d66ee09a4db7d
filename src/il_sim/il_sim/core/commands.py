"""A player's Command message into the core's action arrays: the one translation the node and trainers share."""
from __future__ import annotations

from il_msgs_py.messages import Catch, Command, Dash, Kick, Move, Turn
from il_msgs_py.server_params import ServerParams

from . import physics
from .state import VIEW_WIDTHS

BODY_KIND = {Dash: physics.DASH, Turn: physics.TURN, Kick: physics.KICK, Catch: physics.CATCH, Move: physics.MOVE}


def _ranges(body, params: ServerParams):
    """(value, low, high, name) of each argument of a body command, in arg1, arg2 order."""
    if isinstance(body, Dash):
        return ((body.power, params.min_dash_power, params.max_dash_power, 'dash.power'),
                (body.direction, params.minmoment, params.maxmoment, 'dash.direction'))
    if isinstance(body, Turn):
        return ((body.moment, params.minmoment, params.maxmoment, 'turn.moment'),)
    if isinstance(body, Kick):
        return ((body.power, params.minpower, params.maxpower, 'kick.power'),
                (body.direction, params.minmoment, params.maxmoment, 'kick.direction'))
    if isinstance(body, Catch):
        return ((body.direction, params.minmoment, params.maxmoment, 'catch.direction'),)
    hx = params.field.pitch_length / 2 + params.field.pitch_margin
    hy = params.field.pitch_width / 2 + params.field.pitch_margin
    return ((body.x, -hx, hx, 'move.x'), (body.y, -hy, hy, 'move.y'))


def _clamped(value: float, low: float, high: float) -> float:
    return min(max(value, low), high)


def set_command(actions: physics.Actions, b: int, p: int, cmd: Command, params: ServerParams) -> list[str]:
    """Write cmd (body command, turn_neck, change_view) into row (b, p) of actions. Returns the names of the
    arguments that are out of range, which are written clamped, as the server clamps them (the physics clamps
    to the same ranges: a value beyond float32, e.g. 1e39, would otherwise be written as inf and refused).
    `say` is the caller's. A ValueError naming the argument for one that is not finite (a NaN has no clamped
    value: it would spread to the player's position and stamina), before anything is written."""
    body = _ranges(cmd.body, params) if cmd.body is not None else ()
    neck = ((cmd.turn_neck, params.minneckmoment, params.maxneckmoment, 'turn_neck.moment'),) \
        if cmd.turn_neck is not None else ()
    physics.require_finite(**{name: value for value, _, _, name in body + neck})
    if body:
        actions.kind[b, p] = BODY_KIND[type(cmd.body)]
        actions.arg1[b, p] = _clamped(*body[0][:3])
        actions.arg2[b, p] = _clamped(*body[1][:3]) if len(body) > 1 else 0.0
    if neck:
        actions.turn_neck[b, p] = _clamped(*neck[0][:3])
    if cmd.change_view is not None:
        actions.change_view[b, p] = VIEW_WIDTHS.index(cmd.change_view)
    return [name for value, lo, hi, name in body + neck if not lo <= value <= hi]
