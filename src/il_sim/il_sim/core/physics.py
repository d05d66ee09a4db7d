"""One cycle of the soccer server's physics for a whole batch: commands, motion, collisions, stamina.

Each function works on every world and player at once; per-player branching is done with masks, and the
rarer commands (kick, catch, move) on the gathered indices of the players that sent them.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np

from .params import NoiseConfig, ServerParams
from .state import COUNT, LEFT, VIEW_WIDTHS, WorldBatch

NO_BODY, DASH, TURN, KICK, CATCH, MOVE = range(6)
BODY_KINDS = ('none', 'dash', 'turn', 'kick', 'catch', 'move')

# Why a body command was not carried out (StepReport.refused); 0 means it was. not_finite and unknown_command
# refuse the player's whole command, extras included (refuse_malformed).
REFUSED_REASONS = ('', 'not_kickable', 'kick_not_allowed', 'move_not_allowed', 'catch_not_allowed', 'not_finite',
                   'unknown_command')
NOT_KICKABLE, KICK_NOT_ALLOWED, MOVE_NOT_ALLOWED, CATCH_NOT_ALLOWED, NOT_FINITE, UNKNOWN_COMMAND = range(1, 7)

DEG = np.float32(np.pi / 180.0)
_PAIR_BLOCK_ELEMENTS = 65536     # worlds x P x P per block of the pair test (about 256 kB a temporary)


@dataclass
class Actions:
    """Every player's commands for one cycle. A player that sends nothing has kind NO_BODY and no extras."""

    kind: np.ndarray         # (B, P) int8, one of NO_BODY..MOVE
    arg1: np.ndarray         # (B, P) float32: dash power, turn moment, kick power, catch direction, move x
    arg2: np.ndarray         # (B, P) float32: dash direction, kick direction, move y
    turn_neck: np.ndarray    # (B, P) float32 neck moment, NaN when not sent
    change_view: np.ndarray  # (B, P) int8 view width to switch to, -1 when not sent

    @classmethod
    def idle(cls, batch: int, players: int) -> 'Actions':
        return cls(kind=np.zeros((batch, players), np.int8),
                   arg1=np.zeros((batch, players), np.float32),
                   arg2=np.zeros((batch, players), np.float32),
                   turn_neck=np.full((batch, players), np.nan, np.float32),
                   change_view=np.full((batch, players), -1, np.int8))


def require_finite(**values: float) -> None:
    """A ValueError naming the first value that is not finite: a NaN placed in a world, or in a command, would
    spread to every object that touches it (np.clip keeps it)."""
    for name, v in values.items():
        if not math.isfinite(v):
            raise ValueError(f'{name} must be finite, got {v}')


def refuse_malformed(act: Actions) -> tuple[Actions, np.ndarray]:
    """act less the players' commands that cannot be carried out, and (B, P) int8: why each was taken out
    (REFUSED_REASONS index, 0 for none). Such a command is refused whole: body command, turn_neck and
    change_view. not_finite: an argument that is not finite; a NaN has no clamped value (np.clip keeps it) and
    would spread to the player's position and stamina (turn_neck's NaN is "not sent", an infinite one is
    refused). unknown_command: a kind outside BODY_KINDS or a change_view outside VIEW_WIDTHS (and not -1),
    which nothing could carry out or would index past the view tables. act itself is left as it was: a
    trainer may step the same arrays again."""
    # the body commands that use arg2; compared one by one, as np.isin costs ~0.1 ms a call on arrays this small
    uses_arg2 = (act.kind == DASH) | (act.kind == KICK) | (act.kind == MOVE)
    body_ok = np.isfinite(act.arg1) & (np.isfinite(act.arg2) | ~uses_arg2)
    not_finite = ((act.kind != NO_BODY) & ~body_ok) | np.isinf(act.turn_neck)
    unknown = (act.kind < 0) | (act.kind >= len(BODY_KINDS)) | (act.change_view < -1) \
        | (act.change_view >= len(VIEW_WIDTHS))
    why = np.where(unknown, UNKNOWN_COMMAND, np.where(not_finite, NOT_FINITE, 0)).astype(np.int8)
    bad = why > 0
    if not bad.any():
        return act, why
    kind, turn_neck, change_view = act.kind.copy(), act.turn_neck.copy(), act.change_view.copy()
    kind[bad], turn_neck[bad], change_view[bad] = NO_BODY, np.nan, -1
    return replace(act, kind=kind, turn_neck=turn_neck, change_view=change_view), why


def normalize_deg(a):
    """Angles into [-180, 180)."""
    return (a + 180.0) % 360.0 - 180.0


def polar(length, deg):
    rad = deg * DEG
    return np.stack([length * np.cos(rad), length * np.sin(rad)], axis=-1)


def _clip_norm(v: np.ndarray, vmax: float) -> np.ndarray:
    """Scale each vector of v (..., 2) down to at most vmax long."""
    n = np.sqrt(v[..., 0] ** 2 + v[..., 1] ** 2)
    scale = np.where(n > vmax, vmax / np.maximum(n, 1e-9), 1.0).astype(np.float32)
    return v * scale[..., None]


def _random_polar(rng: np.random.Generator, max_length: np.ndarray) -> np.ndarray:
    """polar(U(0, max_length), U(-180, 180)) for each element of max_length."""
    r = rng.random(max_length.shape, dtype=np.float32) * max_length
    return polar(r, rng.random(max_length.shape, dtype=np.float32) * 360.0 - 180.0)


def dash_direction_rate(d: np.ndarray, params: ServerParams) -> np.ndarray:
    """The spec's dir_rate for a dash at relative direction d (degrees, already rounded)."""
    a = np.abs(d)
    front = params.side_dash_rate + (1.0 - params.side_dash_rate) * (1.0 - a / 90.0)
    back = params.back_dash_rate - (params.back_dash_rate - params.side_dash_rate) * (1.0 - (a - 90.0) / 90.0)
    return np.where(a <= 90.0, front, back).astype(np.float32)


def apply_commands(w: WorldBatch, act: Actions, params: ServerParams, noise: NoiseConfig,
                   rng: np.random.Generator, kick_allowed: np.ndarray, move_allowed: np.ndarray):
    """Carry out this cycle's body commands and extras. Returns (player accel, ball accel, refused,
    kicked) where kicked is (B, P) bool: who actually kicked the ball."""
    B, P = w.batch, w.n_players
    f32 = np.float32
    refused = np.zeros((B, P), np.int8)
    kind = act.kind
    counts = w.counts

    # turn
    is_turn = kind == TURN
    if is_turn.any():
        moment = np.clip(act.arg1, params.minmoment, params.maxmoment)
        if noise.turn:
            moment = moment * (1.0 + (rng.random((B, P), dtype=f32) * 2.0 - 1.0) * params.player_rand)
        speed = np.sqrt(w.vel[..., 0] ** 2 + w.vel[..., 1] ** 2)
        delta = moment / (1.0 + params.inertia_moment * speed)
        w.body[:] = np.where(is_turn, normalize_deg(w.body + delta), w.body)
        counts[..., COUNT['turn']] += is_turn

    # dash
    accel = np.zeros((B, P, 2), f32)
    is_dash = kind == DASH
    if is_dash.any():
        power = np.clip(act.arg1, params.min_dash_power, params.max_dash_power)
        power = np.where(is_dash, np.minimum(power, w.stamina), 0.0).astype(f32)
        d = np.rint(np.clip(act.arg2, params.minmoment, params.maxmoment))
        a = w.effort * power * dash_direction_rate(d, params) * params.dash_power_rate
        accel = polar(a, w.body + d).astype(f32)
        w.stamina -= power
        counts[..., COUNT['dash']] += is_dash

    # kick: only the players that sent one, gathered
    ball_accel = np.zeros((B, 2), f32)
    kicked = np.zeros((B, P), bool)
    bi, pi = np.nonzero(kind == KICK)
    if bi.size:
        rel = w.ball_pos[bi] - w.pos[bi, pi]
        centre = np.sqrt(rel[:, 0] ** 2 + rel[:, 1] ** 2)
        ok_rule = kick_allowed[bi, pi]
        ok_reach = centre <= params.kickable_distance
        refused[bi, pi] = np.where(~ok_rule, KICK_NOT_ALLOWED, np.where(~ok_reach, NOT_KICKABLE, 0))
        ok = ok_rule & ok_reach
        bi, pi, rel, centre = bi[ok], pi[ok], rel[ok], centre[ok]
        if bi.size:
            power = np.clip(act.arg1[bi, pi], params.minpower, params.maxpower)
            kdir = np.clip(act.arg2[bi, pi], params.minmoment, params.maxmoment)
            dir_diff = np.abs(normalize_deg(np.degrees(np.arctan2(rel[:, 1], rel[:, 0])) - w.body[bi, pi]))
            dist = np.maximum(centre - params.player_size - params.ball_size, 0.0)
            ep = power * params.kick_power_rate * (
                1.0 - 0.25 * dir_diff / 180.0 - 0.25 * dist / params.kickable_margin)
            acc = polar(ep, w.body[bi, pi] + kdir)
            if noise.kick:
                bv = w.ball_vel[bi]
                speed_rate = 0.5 + 0.5 * np.sqrt(bv[:, 0] ** 2 + bv[:, 1] ** 2) / (
                    params.ball_speed_max * params.ball_decay)
                pos_rate = 0.5 + 0.25 * (dir_diff / 180.0 + dist / params.kickable_margin)
                max_rand = params.kick_rand * np.abs(power) / params.maxpower * (pos_rate + speed_rate)
                acc = acc + _random_polar(rng, max_rand.astype(f32))
            np.add.at(ball_accel, bi, acc.astype(f32))
            kicked[bi, pi] = True
            counts[bi, pi, COUNT['kick']] += 1

    # move: places the player, in its own team's frame (the right team's frame is turned by 180 degrees)
    bi, pi = np.nonzero(kind == MOVE)
    if bi.size:
        ok = move_allowed[bi]
        refused[bi[~ok], pi[~ok]] = MOVE_NOT_ALLOWED
        bi, pi = bi[ok], pi[ok]
        if bi.size:
            sign = np.where(pi < w.n_left, 1.0, -1.0).astype(f32)
            hx = params.field.pitch_length / 2 + params.field.pitch_margin
            hy = params.field.pitch_width / 2 + params.field.pitch_margin
            w.pos[bi, pi, 0] = np.clip(act.arg1[bi, pi], -hx, hx) * sign
            w.pos[bi, pi, 1] = np.clip(act.arg2[bi, pi], -hy, hy) * sign
            w.vel[bi, pi] = 0.0
            counts[bi, pi, COUNT['move']] += 1

    # extras: turn_neck and change_view come with any body command
    has_neck = ~np.isnan(act.turn_neck)
    if has_neck.any():
        moment = np.clip(np.nan_to_num(act.turn_neck), params.minneckmoment, params.maxneckmoment)
        w.neck[:] = np.where(has_neck, np.clip(w.neck + moment, params.minneckang, params.maxneckang), w.neck)
        counts[..., COUNT['turn_neck']] += has_neck
    has_view = act.change_view >= 0
    if has_view.any():
        w.view_width[:] = np.where(has_view, act.change_view, w.view_width)
        counts[..., COUNT['change_view']] += has_view
    return accel, ball_accel, refused, kicked


def move_objects(w: WorldBatch, accel: np.ndarray, ball_accel: np.ndarray, params: ServerParams,
                 noise: NoiseConfig, rng: np.random.Generator, ball_free: np.ndarray) -> None:
    """The spec's motion step for every player and the ball; a ball that is not free (held for a set
    play) keeps still."""
    f32 = np.float32
    v = w.vel + _clip_norm(accel, params.player_accel_max)
    v = _clip_norm(v, params.player_speed_max)
    if noise.motion:
        speed = np.sqrt(v[..., 0] ** 2 + v[..., 1] ** 2)
        v = v + _random_polar(rng, (params.player_rand * speed).astype(f32))
    w.pos += v
    w.vel[:] = v * params.player_decay

    bv = w.ball_vel + _clip_norm(ball_accel, params.ball_accel_max)
    bv = _clip_norm(bv, params.ball_speed_max)
    if noise.motion:
        speed = np.sqrt(bv[:, 0] ** 2 + bv[:, 1] ** 2)
        bv = bv + _random_polar(rng, (params.ball_rand * speed).astype(f32))
    bv = np.where(ball_free[:, None], bv, 0.0).astype(f32)
    w.ball_pos += bv
    w.ball_vel[:] = bv * params.ball_decay


@functools.lru_cache(maxsize=None)
def _lower_triangle_inf(n: int) -> np.ndarray:
    return np.where(np.triu(np.ones((n, n), bool), 1), 0.0, np.inf).astype(np.float32)


def resolve_collisions(w: WorldBatch, params: ServerParams, ball_free: np.ndarray) -> np.ndarray:
    """Push overlapping objects apart symmetrically to touching distance; each object that collided gets
    v *= -0.1. Returns (B, P) bool: which players touched the ball."""
    B, P = w.batch, w.n_players
    touched = np.zeros((B, P), bool)
    collided = np.zeros((B, P), bool)
    ball_collided = np.zeros(B, bool)

    # ball and players
    r = params.player_size + params.ball_size
    rel = w.ball_pos[:, None, :] - w.pos                      # (B, P, 2), player -> ball
    d2 = rel[..., 0] ** 2 + rel[..., 1] ** 2
    bi, pi = np.nonzero((d2 < r * r) & ball_free[:, None])
    if bi.size:
        d = np.sqrt(d2[bi, pi])
        n = np.where(d[:, None] > 1e-6, rel[bi, pi] / np.maximum(d, 1e-6)[:, None], np.array([1.0, 0.0]))
        push = (0.5 * (r - d))[:, None] * n
        np.add.at(w.ball_pos, bi, push.astype(np.float32))
        np.add.at(w.pos, (bi, pi), (-push).astype(np.float32))
        touched[bi, pi] = True
        collided[bi, pi] = True
        ball_collided[bi] = True

    # player pairs: all pairs by broadcasting (cheaper than gathering the upper triangle's indices), a
    # block of worlds at a time so that the (worlds, P, P) temporaries stay in the CPU's cache
    if P > 1:
        rr = 2 * params.player_size
        tri = _lower_triangle_inf(P)                  # each pair once, never a player with itself
        block = max(1, _PAIR_BLOCK_ELEMENTS // (P * P))
        hits = []
        for b0 in range(0, B, block):
            x, y = w.pos[b0:b0 + block, :, 0], w.pos[b0:b0 + block, :, 1]
            dx = x[:, None, :] - x[:, :, None]        # (worlds, i, j): from i to j
            dy = y[:, None, :] - y[:, :, None]
            d2 = dx * dx + dy * dy
            d2 += tri
            bk, ii, jj = np.nonzero(d2 < rr * rr)
            if bk.size:
                hits.append((bk + b0, ii, jj, dx[bk, ii, jj], dy[bk, ii, jj], d2[bk, ii, jj]))
        if hits:
            bk, ii, jj, rx, ry, d2 = (np.concatenate(c) for c in zip(*hits))
            d = np.sqrt(d2)
            rel = np.stack([rx, ry], axis=-1)
            n = np.where(d[:, None] > 1e-6, rel / np.maximum(d, 1e-6)[:, None], np.array([1.0, 0.0]))
            push = ((0.5 * (rr - d))[:, None] * n).astype(np.float32)
            np.add.at(w.pos, (bk, jj), push)
            np.add.at(w.pos, (bk, ii), -push)
            collided[bk, ii] = True
            collided[bk, jj] = True

    if collided.any():
        w.vel[collided] *= -0.1
    if ball_collided.any():
        w.ball_vel[ball_collided] *= -0.1
    return touched


def update_stamina(w: WorldBatch, params: ServerParams) -> None:
    """The spec's end-of-cycle stamina, recovery and effort update."""
    smax = params.stamina_max
    low = w.stamina <= params.recover_dec_thr * smax
    w.recovery[:] = np.where(low, np.maximum(w.recovery - params.recover_dec, params.recover_min), w.recovery)
    low_effort = w.stamina <= params.effort_dec_thr * smax
    w.effort[:] = np.where(low_effort, np.maximum(w.effort - params.effort_dec, params.effort_min), w.effort)
    high = w.stamina >= params.effort_inc_thr * smax
    w.effort[:] = np.where(high, np.minimum(w.effort + params.effort_inc, 1.0), w.effort)
    inc = np.minimum(np.minimum(w.recovery * params.stamina_inc_max, smax - w.stamina), w.capacity)
    inc = np.maximum(inc, 0.0)
    w.stamina += inc
    w.capacity -= inc


def catch(w: WorldBatch, act: Actions, params: ServerParams, catch_allowed: np.ndarray,
          refused: np.ndarray) -> np.ndarray:
    """The goalie's catch: inside its own penalty area (on the field side of its goal line), the ball within
    the catchable rectangle in the direction body + catch direction. Returns (B,) int: index of the goalie that
    caught, -1 otherwise."""
    caught = np.full(w.batch, -1, np.int64)
    bi, pi = np.nonzero(act.kind == CATCH)
    if not bi.size:
        return caught
    f = params.field
    side = np.where(pi < w.n_left, LEFT, 1)
    unum = np.where(side == LEFT, pi + 1, pi - w.n_left + 1)
    own_goal_x = np.where(side == LEFT, -f.pitch_length / 2, f.pitch_length / 2)
    x, y = w.pos[bi, pi, 0], w.pos[bi, pi, 1]
    into_field = np.where(side == LEFT, x - own_goal_x, own_goal_x - x)   # from its goal line, towards play
    in_area = (into_field >= 0) & (into_field <= f.penalty_area_length) & (np.abs(y) <= f.penalty_area_width / 2)
    ok_rule = catch_allowed[bi] & (unum == params.goalie_unum) & in_area
    rel = w.ball_pos[bi] - w.pos[bi, pi]
    a = (w.body[bi, pi] + np.clip(act.arg1[bi, pi], params.minmoment, params.maxmoment)) * DEG
    along = rel[:, 0] * np.cos(a) + rel[:, 1] * np.sin(a)
    across = -rel[:, 0] * np.sin(a) + rel[:, 1] * np.cos(a)
    ok_reach = (along >= 0) & (along <= params.catchable_area_l) & (np.abs(across) <= params.catchable_area_w / 2)
    refused[bi[~ok_rule], pi[~ok_rule]] = CATCH_NOT_ALLOWED
    ok = ok_rule & ok_reach
    w.counts[bi[ok_rule], pi[ok_rule], COUNT['catch']] += 1
    caught[bi[ok]] = pi[ok]
    return caught
