"""The referee: play modes, goals, balls out, set plays, halves — for every world of a batch at once."""
from __future__ import annotations

import numpy as np

from il_msgs_py.contract import PLAY_MODES

from .params import ServerParams
from .physics import polar
from .state import LEFT, PLAY_MODE, RIGHT, WorldBatch

M = PLAY_MODE
# Set plays, as (mode for the left team, mode for the right team): the ball waits at a spot until the
# owning team kicks it, opponents are kept set_play_clearance away.
SET_PLAYS = [(M['kick_off_l'], M['kick_off_r']), (M['kick_in_l'], M['kick_in_r']),
             (M['corner_kick_l'], M['corner_kick_r']), (M['goal_kick_l'], M['goal_kick_r']),
             (M['free_kick_l'], M['free_kick_r'])]
_OWNER = np.full(len(PLAY_MODES), -1, np.int8)
for _l, _r in SET_PLAYS:
    _OWNER[_l], _OWNER[_r] = LEFT, RIGHT
_PAUSED = np.zeros(len(PLAY_MODES), bool)   # the ball is dead: nobody kicks, the ball stays put
for _m in ('before_kick_off', 'goal_l', 'goal_r', 'time_over'):
    _PAUSED[M[_m]] = True
_MOVE_OK = np.zeros(len(PLAY_MODES), bool)
for _m in ('before_kick_off', 'goal_l', 'goal_r'):
    _MOVE_OK[M[_m]] = True


def set_play_owner(w: WorldBatch) -> np.ndarray:
    """(B,) int8: the side whose set play it is, -1 in play_on and the paused modes."""
    return _OWNER[w.play_mode]


def kick_allowed(w: WorldBatch) -> np.ndarray:
    """(B, P) bool: in play_on anyone may kick; in a set play only the owning team; never when paused."""
    owner = set_play_owner(w)
    on = w.play_mode == M['play_on']
    return on[:, None] | (owner[:, None] == w.side[None, :])


def move_allowed(w: WorldBatch) -> np.ndarray:
    """(B,) bool: `move` is obeyed before kick-off and after a goal only."""
    return _MOVE_OK[w.play_mode]


def ball_free(w: WorldBatch, kicked: np.ndarray) -> np.ndarray:
    """(B,) bool: the ball moves in play_on, and in a set play from the cycle its owner kicks it."""
    return (w.play_mode == M['play_on']) | ((set_play_owner(w) >= 0) & kicked.any(axis=1))


def _set_mode(w: WorldBatch, worlds: np.ndarray, mode) -> None:
    if not worlds.size:
        return
    w.play_mode[worlds] = mode
    w.mode_cycles[worlds] = 0


def _kick_off_positions(w: WorldBatch, worlds: np.ndarray, params: ServerParams) -> None:
    """At a kick-off the ball goes to the centre spot and any player in the other half is put back in its
    own (mirrored across the half-way line), as the server does for players that did not move."""
    w.ball_pos[worlds] = 0.0
    w.ball_vel[worlds] = 0.0
    x = w.pos[worlds, :, 0]
    wrong = np.where(w.side[None, :] == LEFT, x > 0, x < 0)
    w.pos[worlds, :, 0] = np.where(wrong, -x, x)
    w.vel[worlds] = 0.0


def _clear_opponents(w: WorldBatch, params: ServerParams) -> None:
    """During set plays, opponents of the owner within set_play_clearance of the ball are moved out."""
    owner = set_play_owner(w)
    in_set_play = owner >= 0
    if not in_set_play.any():
        return
    bi = np.nonzero(in_set_play)[0]
    rel = w.pos[bi] - w.ball_pos[bi, None, :]
    d = np.sqrt(rel[..., 0] ** 2 + rel[..., 1] ** 2)
    r = params.set_play_clearance
    near = (d < r) & (w.side[None, :] != owner[bi, None])
    if near.any():
        k, p = np.nonzero(near)
        n = rel[k, p] / np.maximum(d[k, p], 1e-6)[:, None]
        n[d[k, p] < 1e-6] = (-1.0, 0.0)
        w.pos[bi[k], p] = w.ball_pos[bi[k]] + n * r


def _place_players_in_field(w: WorldBatch, worlds: np.ndarray, params: ServerParams) -> None:
    """Players beyond the pitch margin go to the nearest point of its edge, as the server does at a drop
    ball (Stadium::placePlayersInField); in play_on nothing keeps a player near the field."""
    f = params.field
    hx, hy = f.pitch_length / 2 + f.pitch_margin, f.pitch_width / 2 + f.pitch_margin
    w.pos[worlds, :, 0] = np.clip(w.pos[worlds, :, 0], -hx, hx)
    w.pos[worlds, :, 1] = np.clip(w.pos[worlds, :, 1], -hy, hy)


def _carry_held_ball(w: WorldBatch, params: ServerParams) -> None:
    """A goalie holding the ball after a catch has it in front of it, touching its body, wherever it goes:
    re-placed every cycle after motion and collisions, as the server does (Stadium::incMovableObjects). Not on
    its centre: a kick would then find the ball in no direction from its body."""
    g = w.goalie_holds.astype(np.intp)
    own_free_kick = np.where(w.side[g] == LEFT, M['free_kick_l'], M['free_kick_r'])
    holds = (g >= 0) & (w.play_mode == own_free_kick)
    if not holds.any():
        return
    bi, g = np.nonzero(holds)[0], g[holds]
    w.ball_pos[bi] = w.pos[bi, g] + polar(params.player_size + params.ball_size, w.body[bi, g])
    w.ball_vel[bi] = 0.0


def referee(w: WorldBatch, params: ServerParams, kicked: np.ndarray, touched: np.ndarray,
            caught: np.ndarray, ball_before: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Judge the cycle that just moved; ball_before is the ball's position before this cycle's motion (a goal
    is judged on the path the ball took). Returns (B,) bool: worlds whose play mode changed (the referee
    announces it to every player)."""
    f = params.field
    before = w.play_mode.copy()
    side = w.side
    # one cycle more in the mode it was in, counted before anything below changes it: a mode set in this cycle
    # starts at 0 however it was set, so that the goal mode lasts after_goal_wait cycles and a set play is
    # dropped after drop_ball_time ones (rcssserver's waits), and a wait of 1 still shows (announces) the mode
    w.mode_cycles += 1
    # who touched the ball last: a kicker if any kicked, else a player it collided with; among several in one
    # cycle, one at random, as the server processes its players in a shuffled order
    cands = np.where(kicked.any(axis=1)[:, None], kicked, touched)
    n = cands.sum(axis=1)
    bi = np.nonzero(n > 0)[0]
    if bi.size:
        p = cands[bi].argmax(axis=1)
        many = n[bi] > 1
        if many.any():
            k = rng.integers(n[bi][many])                 # the k-th candidate, counting from 0
            p[many] = (np.cumsum(cands[bi][many], axis=1) <= k[:, None]).sum(axis=1)
        w.last_touch[bi] = side[p]

    # a kick in a set play by its owner restarts play
    owner = set_play_owner(w)
    restart = (owner >= 0) & kicked.any(axis=1)
    if restart.any():
        _set_mode(w, np.nonzero(restart)[0], M['play_on'])
        w.goalie_holds[restart] = -1

    # goalie catch -> free kick for the goalie's team, ball in the goalie's hands
    got = caught >= 0
    if got.any():
        bi = np.nonzero(got)[0]
        g = caught[bi]
        _set_mode(w, bi, np.where(side[g] == LEFT, M['free_kick_l'], M['free_kick_r']))
        w.goalie_holds[bi] = g
        w.last_touch[bi] = side[g]
    _carry_held_ball(w, params)

    on = w.play_mode == M['play_on']
    bx, by = w.ball_pos[:, 0], w.ball_pos[:, 1]
    half_l, half_w = f.pitch_length / 2, f.pitch_width / 2
    line = half_l + params.ball_size                      # beyond it the ball is wholly over the goal line
    beyond_x = np.abs(bx) > line
    # a goal when the straight path from the ball's previous position crosses the goal line between the posts,
    # wherever the ball ends (rcssserver Referee::crossGoalLine, which widens the mouth by a post radius:
    # there are no posts here)
    px, py = ball_before[:, 0], ball_before[:, 1]
    crossed = on & beyond_x & (np.abs(px) <= line)
    t = (np.copysign(line, bx) - px) / np.where(crossed, bx - px, 1.0)   # bx != px where it crossed
    goal = crossed & (np.abs(py + t * (by - py)) <= f.goal_width / 2)
    if goal.any():
        bi = np.nonzero(goal)[0]
        scorer = np.where(bx[bi] > 0, LEFT, RIGHT)
        np.add.at(w.score, (bi, scorer), 1)
        _set_mode(w, bi, np.where(scorer == LEFT, M['goal_l'], M['goal_r']))
        w.ball_pos[bi] = 0.0
        w.ball_vel[bi] = 0.0

    out_side = on & ~goal & (np.abs(by) > half_w + params.ball_size)
    if out_side.any():
        bi = np.nonzero(out_side)[0]
        taker = np.where(w.last_touch[bi] == LEFT, RIGHT, LEFT)
        _set_mode(w, bi, np.where(taker == LEFT, M['kick_in_l'], M['kick_in_r']))
        w.ball_pos[bi, 0] = np.clip(bx[bi], -half_l, half_l)
        w.ball_pos[bi, 1] = np.sign(by[bi]) * half_w
        w.ball_vel[bi] = 0.0

    out_end = on & ~goal & ~out_side & beyond_x
    if out_end.any():
        bi = np.nonzero(out_end)[0]
        defender = np.where(bx[bi] > 0, RIGHT, LEFT)    # the team whose goal line it crossed
        corner = w.last_touch[bi] == defender
        attacker = 1 - defender
        mode = np.where(corner, np.where(attacker == LEFT, M['corner_kick_l'], M['corner_kick_r']),
                        np.where(defender == LEFT, M['goal_kick_l'], M['goal_kick_r']))
        _set_mode(w, bi, mode)
        sx, sy = np.sign(bx[bi]), np.where(by[bi] >= 0, 1.0, -1.0)
        m = params.corner_kick_margin
        w.ball_pos[bi, 0] = np.where(corner, sx * (half_l - m), sx * (half_l - f.goal_area_length))
        w.ball_pos[bi, 1] = np.where(corner, sy * (half_w - m), sy * f.goal_area_width / 2)
        w.ball_vel[bi] = 0.0

    # timed transitions
    kick_off_side = np.where(w.half == 1, M['kick_off_l'], M['kick_off_r'])
    start = (w.play_mode == M['before_kick_off']) & (w.mode_cycles >= params.kick_off_wait)
    after_goal = ((w.play_mode == M['goal_l']) | (w.play_mode == M['goal_r'])) \
        & (w.mode_cycles >= params.after_goal_wait)
    conceded = np.where(w.play_mode == M['goal_l'], M['kick_off_r'], M['kick_off_l'])
    kick_off = start | after_goal
    if kick_off.any():
        bi = np.nonzero(kick_off)[0]
        _set_mode(w, bi, np.where(start[bi], kick_off_side[bi], conceded[bi]))
        _kick_off_positions(w, bi, params)
    drop = (set_play_owner(w) >= 0) & (w.mode_cycles >= params.drop_ball_time)
    if drop.any():
        _set_mode(w, np.nonzero(drop)[0], M['play_on'])
        w.goalie_holds[drop] = -1
        _place_players_in_field(w, np.nonzero(drop)[0], params)

    # halves: the clock counts every cycle; the half ends when it reaches half_time * half
    w.cycle += (w.play_mode != M['time_over'])
    end_half = (w.cycle >= params.half_time * w.half.astype(np.int32)) & (w.play_mode != M['time_over'])
    if end_half.any():
        bi = np.nonzero(end_half)[0]
        w.goalie_holds[bi] = -1
        last = w.half[bi] >= params.halves
        _set_mode(w, bi[last], M['time_over'])
        nxt = bi[~last]
        if nxt.size:
            w.half[nxt] += 1
            _set_mode(w, nxt, M['before_kick_off'])
            w.ball_pos[nxt] = 0.0
            w.ball_vel[nxt] = 0.0
            w.stamina[nxt] = params.stamina_max
            w.effort[nxt] = 1.0
            w.recovery[nxt] = 1.0
            w.capacity[nxt] = params.stamina_capacity
    w.ball_vel[w.play_mode != M['play_on']] = 0.0
    _clear_opponents(w, params)
    return w.play_mode != before
