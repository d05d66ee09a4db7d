"""Percepts for a whole batch: the visual sensor (rcssserver's high-quality visual sender) and the body sensor.

Everything is computed for all B worlds and all P observers at once, in float32, with numpy only (no ROS).
The model follows rcssserver's VisualSenderPlayerV1..V8 (sendHighBall, sendHighPlayer, sendHighFlag, sendLine,
calcVel, calcQuantDist), in the il frame: metres, y up, angles counter-clockwise in degrees. A player's face
direction is body + neck; every `dir` below is relative to the observer's face, positive counter-clockwise (to
the left), in (-180, 180].

When a visual arrives (`advance_view_phase`): view_phase counts the cycles since the last visual percept. Each
cycle (at its end) the simulator calls `advance_view_phase`, which adds one; when view_phase then reaches
view_interval(view_width) (1, 2, 3 for narrow, normal, wide) the player's visual is due this cycle and
view_phase is reset to 0. From view_phase 0 a normal-view player so gets a visual every second cycle. This is
the server's `incSendCount(); if (sendCount() >= visualSendInterval()) resetSendCount(), send`.

What a due observer sees:
- In the view cone, |dir| < view_width / 2 (the exact direction, before rounding):
  ball and players with dist' = Q(exp(Q(ln d, quantize_step)), dist_quantize) where Q(v, q) = rint(v / q) * q,
  flags with quantize_step_l instead; dir rounded to dir_quantize. Ball and players also get
  distchg = d' * Q((v_rel . e) / d, dist_chg_quantize) and dirchg = Q(deg((e_x v_rel_y - e_y v_rel_x) / d),
  dir_chg_quantize), v_rel = v_obj - v_self, e = (p_obj - p_self) / d (the server's calcVel).
  A player in the cone loses its team with probability (d' - team_far_length) / (team_too_far_length -
  team_far_length), else its uniform number with probability (d' - unum_far_length) / (unum_too_far_length -
  unum_far_length) (both clipped to [0, 1]). Only when both are known does the observer get distchg/dirchg and
  the seen player's body_dir and head_dir (its body and face direction relative to the observer's face,
  rounded to dir_quantize). The ball's distchg/dirchg are dropped with the unum probability (server).
- Outside the cone but within visible_distance (d <= visible_distance): the ball and players, with quantised
  dist and rounded dir, no identity, no changes, in_cone False. Flags outside the cone are not reported (the
  server reports them as an anonymous close flag 'F'; kept out for simplicity: a flag without a name tells a
  player nothing it can localise with).
- Lines, as the server's sendLine: see `VisualBatch` for the definition of a line's dist and dir.
With NoiseConfig(vision=False) distances and directions are exact (no quantisation, no rounding) and no
identity is lost at random (a player in the cone always has team, number and changes; outside the cone,
within visible_distance, still none).

Randomness only from the `rng` passed in, so one seed gives identical percepts. Distances are quantised with a
lookup table from k = rint(ln(d) / q) to Q(exp(k q), dist_quantize) (no exp per object); float32 arithmetic may
differ from the server's double precision only for distances within ~1e-6 of a quantisation boundary.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from il_msgs_py.contract import PLAY_MODES  # noqa: F401  (play mode names are the caller's)
from il_msgs_py.messages import BodySense, Heard, Percept, SeenBall, SeenMarker, SeenPlayer, Visual

from .params import NoiseConfig, ServerParams
from .state import COUNT_NAMES, SIDE_NAMES, VIEW_WIDTHS, WorldBatch

__all__ = ['VisualBatch', 'BodySenseBatch', 'visual_due', 'advance_view_phase', 'compute_visual',
           'body_sense', 'percept_messages', 'percept_message', 'FLAG_NAMES', 'LINE_NAMES']

_F32 = np.float32
_RAD2DEG = _F32(180.0 / np.pi)
_DEG2RAD = _F32(np.pi / 180.0)
_EPS2 = _F32(1e-20)        # added to squared distances: ln(0) and 0/0 never happen (the server adds EPS to d)
_CHUNK_ELEMENTS = 24576    # observer rows x objects per chunk: keeps the working set in the CPU's L2 cache

_DEFAULT_FIELD = ServerParams().field
FLAG_NAMES: tuple[str, ...] = tuple(_DEFAULT_FIELD.flags())   # order of the F axis of VisualBatch.flags_*
LINE_NAMES: tuple[str, ...] = ('l l', 'l r', 'l t', 'l b')    # order of the 4-axis of VisualBatch.lines_*


# ---------------------------------------------------------------------------------------------------------
# constants derived from the parameters (cached per ServerParams)

class _DistTable:
    """k = rint(ln(d) / q) -> Q(exp(k q), dist_quantize), and the identity-loss thresholds of that distance.

    Index i = k - kmin. Below kmin every distance quantises to 0 (exp(k q) < dist_quantize / 2), so clipping
    there is exact; the top covers distances up to 1e6 m."""

    def __init__(self, q: float, params: ServerParams):
        dq = params.dist_quantize
        self.kmin = int(np.floor(np.log(dq * 0.1) / q))
        kmax = int(np.ceil(np.log(1e6) / q))
        k = np.arange(self.kmin, kmax + 1, dtype=np.float64)
        dist = np.rint(np.exp(k * q) / dq) * dq
        self.dist = dist.astype(_F32)
        self.size = len(k)
        self.scale = _F32(0.5 / q)              # applied to ln(d^2)
        self.offset = _F32(-self.kmin)

        def prob(far, too_far):
            return np.clip((dist - far) / (too_far - far), 0.0, 1.0)

        p_unum = prob(params.unum_far_length, params.unum_too_far_length)
        p_team = prob(params.team_far_length, params.team_too_far_length)
        # One uniform u per seen player decides both: team known iff u >= p_team; given that (u uniform on
        # [p_team, 1)), number known iff u >= p_team + p_unum (1 - p_team), i.e. with probability 1 - p_unum.
        self.team_thr = p_team.astype(_F32)
        self.unum_thr = (1.0 - (1.0 - p_team) * (1.0 - p_unum)).astype(_F32)
        self.ball_chg_thr = p_unum.astype(_F32)   # the ball's changes are dropped with the unum probability

    def index(self, d2: np.ndarray) -> np.ndarray:
        """Table index of each squared distance (already including _EPS2), int32, clipped to the table."""
        t = np.log(d2)
        t *= self.scale
        t += self.offset
        np.rint(t, out=t)
        np.clip(t, 0, self.size - 1, out=t)
        return t.astype(np.int32)


@dataclass(frozen=True)
class _Consts:
    flag_x: np.ndarray          # (F,) float32
    flag_y: np.ndarray
    flag_names: tuple[str, ...]
    hx: float                   # half pitch length / width (the lines)
    hy: float
    half_width: np.ndarray      # (3,) float32 half view width per view mode
    interval: np.ndarray        # (3,) int16 view interval per view mode
    vis2: np.float32
    obj: _DistTable             # ball and players (quantize_step)
    land: _DistTable            # flags and lines (quantize_step_l)
    dir_q: np.float32
    dir_chg_q: np.float32
    dist_chg_q: np.float32
    digits: dict                # decimals to print quantised values with (messages)


def _decimals(q: float) -> int:
    """How many decimals a multiple of q needs (0.1 -> 1, 0.02 -> 2, 1 -> 0)."""
    for n in range(10):
        if abs(round(q, n) - q) < 1e-12:
            return n
    return 10


@functools.lru_cache(maxsize=16)
def _consts(params: ServerParams) -> _Consts:
    flags = params.field.flags()
    names = tuple(flags)
    if names != FLAG_NAMES:
        raise ValueError('il_sim.core.vision expects the server flags of il_msgs_py.field')
    xy = np.array([flags[n] for n in names], np.float64)
    dd, cd = _decimals(params.dist_quantize), _decimals(params.dist_chg_quantize)
    return _Consts(
        flag_x=xy[:, 0].astype(_F32), flag_y=xy[:, 1].astype(_F32), flag_names=names,
        hx=params.field.pitch_length / 2, hy=params.field.pitch_width / 2,
        half_width=np.array([params.view_width(m) / 2 for m in range(3)], _F32),
        interval=np.array([params.view_interval(m) for m in range(3)], np.int16),
        vis2=_F32(params.visible_distance ** 2),
        obj=_DistTable(params.quantize_step, params), land=_DistTable(params.quantize_step_l, params),
        dir_q=_F32(params.dir_quantize), dir_chg_q=_F32(params.dir_chg_quantize),
        dist_chg_q=_F32(params.dist_chg_quantize),
        digits={'dist': dd, 'dir': _decimals(params.dir_quantize), 'dir_chg': _decimals(params.dir_chg_quantize),
                'dist_chg': dd + cd, 'speed': _decimals(params.body_speed_quantize)})


# ---------------------------------------------------------------------------------------------------------
# when visuals arrive

def visual_due(state: WorldBatch, params: ServerParams) -> np.ndarray:
    """(B, P) bool: whose visual the next `advance_view_phase` makes due (view_phase + 1 >= interval)."""
    return state.view_phase + 1 >= _consts(params).interval[state.view_width]


def advance_view_phase(state: WorldBatch, params: ServerParams) -> np.ndarray:
    """End of a cycle: view_phase += 1; where it reaches view_interval(view_width) the visual is due this cycle
    and view_phase restarts at 0. Returns the (B, P) bool due mask. The only place that rule lives."""
    due = visual_due(state, params)
    state.view_phase += 1
    state.view_phase[due] = 0
    return due


# ---------------------------------------------------------------------------------------------------------
# the visual percept

@dataclass
class VisualBatch:
    """Visual percepts of the observers of B' worlds (B' = len(worlds), or all B), as arrays.

    Shapes: (B', P) per observer, (B', P, P) observer x seen player, (B', P, F) observer x flag (F = 55, in
    FLAG_NAMES order), (B', P, 4) observer x line (LINE_NAMES order: 'l l', 'l r', 'l t', 'l b'). Rows of
    observers that are not `due` have every mask False (their values are 0 or unspecified). Values are only
    meaningful where the matching seen mask is set.

    Distances in metres (quantised unless exact), directions in degrees relative to the observer's face,
    counter-clockwise positive, in (-180, 180].

    Lines (rcssserver sendLine): for each boundary line, n is its normal pointing from the observer towards
    the line (for a player inside the pitch: 'l l' 180, 'l r' 0, 'l t' 90, 'l b' -90 degrees; flipped for a
    player beyond the line) and s = normalize(n - face). The line is seen iff |s| < 90 and the face-direction
    ray meets the line within its extent (end points included). lines_dist = Q(exp(Q(ln(p / cos s),
    quantize_step_l)), dist_quantize), p the perpendicular distance (the distance along the line of sight);
    lines_dir = s rounded to dir_quantize, i.e. the direction, relative to the face, of the perpendicular from
    the observer to the line. A player recovers its global face direction as n - lines_dir. (The server
    reports s -/+ 90 instead, the direction of the line itself; a bridge converts.) A player inside the pitch
    sees at most 1 line, outside it at most 2: the first seen in l, r, t, b order.
    """

    due: np.ndarray               # (B', P) bool, observers whose visual arrives this cycle
    worlds: np.ndarray | None     # (B',) intp world indices of the state, None: all worlds in order
    exact: bool                   # NoiseConfig.vision was off: nothing quantised
    flags_seen: np.ndarray        # (B', P, F) bool, in the view cone
    flags_dist: np.ndarray        # (B', P, F) float32
    flags_dir: np.ndarray         # (B', P, F) float32
    lines_seen: np.ndarray        # (B', P, 4) bool
    lines_dist: np.ndarray        # (B', P, 4) float32
    lines_dir: np.ndarray         # (B', P, 4) float32
    ball_seen: np.ndarray         # (B', P) bool: in the cone or within visible_distance
    ball_in_cone: np.ndarray      # (B', P) bool
    ball_has_chg: np.ndarray      # (B', P) bool: dist_chg / dir_chg given
    ball_dist: np.ndarray         # (B', P) float32
    ball_dir: np.ndarray          # (B', P) float32
    ball_dist_chg: np.ndarray     # (B', P) float32
    ball_dir_chg: np.ndarray      # (B', P) float32
    players_seen: np.ndarray      # (B', P, P) bool, [observer, target]; never oneself
    players_in_cone: np.ndarray   # (B', P, P) bool
    players_team_known: np.ndarray  # (B', P, P) bool
    players_unum_known: np.ndarray  # (B', P, P) bool; also: dist_chg, dir_chg, body_dir, head_dir given
    players_dist: np.ndarray      # (B', P, P) float32
    players_dir: np.ndarray       # (B', P, P) float32
    players_dist_chg: np.ndarray  # (B', P, P) float32
    players_dir_chg: np.ndarray   # (B', P, P) float32
    players_body_dir: np.ndarray  # (B', P, P) float32, the seen player's body direction relative to the face
    players_head_dir: np.ndarray  # (B', P, P) float32, its face direction (body + neck) relative to the face
    digits: dict | None = None    # decimals of quantised values (for messages); None when exact

    @property
    def ball_near(self) -> np.ndarray:
        """(B', P) bool: sensed only by being within visible_distance."""
        return self.ball_seen & ~self.ball_in_cone

    @property
    def players_has_chg(self) -> np.ndarray:
        """(B', P, P) bool: the server gives changes exactly when team and number are known."""
        return self.players_unum_known

    def row(self, b: int) -> int:
        """Index along the first axis of world b of the state."""
        if self.worlds is None:
            return b
        hits = np.flatnonzero(self.worlds == b)
        if not len(hits):
            raise ValueError(f'world {b} is not in this VisualBatch (worlds {self.worlds.tolist()})')
        return int(hits[0])


def _fix_dir(d: np.ndarray) -> np.ndarray:
    """In place: -180 -> 180, so directions lie in (-180, 180]."""
    np.negative(d, out=d, where=d == -180.0)
    return d


def _normalize(a: np.ndarray) -> np.ndarray:
    """Angles into (-180, 180] (new array)."""
    return a - _F32(360.0) * np.ceil((a - _F32(180.0)) * _F32(1.0 / 360.0))


def _quant(x: np.ndarray, q: np.float32) -> np.ndarray:
    """In place Q(x, q) = rint(x / q) * q."""
    if q == 1.0:
        return np.rint(x, out=x)
    x /= q
    np.rint(x, out=x)
    x *= q
    return x


def _sight(dx, dy, cf, sf, hw, c: _Consts, tab: _DistTable, exact: bool):
    """Direction (rel. to the face), cone mask, squared distance (+eps), distance and table index of objects
    at offset (dx, dy) from observers facing (cf, sf) = (cos, sin) of the face direction."""
    lx = dx * cf
    lx += dy * sf
    ly = dy * cf
    ly -= dx * sf
    ang = np.arctan2(ly, lx, out=ly)
    ang *= _RAD2DEG
    in_cone = np.abs(ang, out=lx) < hw
    d2 = dx * dx
    d2 += dy * dy
    d2 += _EPS2
    if exact:
        return _fix_dir(ang), in_cone, d2, np.sqrt(d2), None
    k = tab.index(d2)
    return _fix_dir(_quant(ang, c.dir_q)), in_cone, d2, tab.dist.take(k), k


def _changes(dx, dy, vx, vy, d2, dist, c: _Consts, exact: bool):
    """calcVel: (dist_chg, dir_chg) of objects at offset (dx, dy) moving at (vx, vy) relative to the observer."""
    inv = np.reciprocal(d2)
    radial = vx * dx
    radial += vy * dy
    radial *= inv                       # (v . e) / d
    turn = vy * dx
    turn -= vx * dy
    turn *= inv
    turn *= _RAD2DEG                    # deg((e_x v_y - e_y v_x) / d)
    if exact:
        radial *= dist                  # v . e
        return radial, turn
    _quant(radial, c.dist_chg_q)
    radial *= dist
    return radial, _quant(turn, c.dir_chg_q)


def _lines(ox, oy, face, cf, sf, c: _Consts, exact: bool):
    """(R, 4) seen, dist, dir of the boundary lines l, r, t, b for observers at (ox, oy) (R, 1) facing `face`
    (degrees, with cos and sin cf, sf)."""
    hx, hy = _F32(c.hx), _F32(c.hy)
    R = ox.shape[0]
    # the normal from the observer towards each line (rcssserver: the outward normal, flipped beyond the line)
    normal = np.empty((R, 4), _F32)
    normal[:, 0:1] = np.where(ox < -hx, 0.0, 180.0)
    normal[:, 1:2] = np.where(ox > hx, 180.0, 0.0)
    normal[:, 2:3] = np.where(oy > hy, -90.0, 90.0)
    normal[:, 3:4] = np.where(oy < -hy, 90.0, -90.0)
    s = _normalize(normal - face)
    visible = np.abs(s) < 90.0
    # signed offsets to the vertical lines (x) and the horizontal ones (y); where the line of sight meets them
    off = np.concatenate([-hx - ox, hx - ox, hy - oy, -hy - oy], axis=1)
    with np.errstate(divide='ignore', invalid='ignore', over='ignore'):
        hit_y = oy + off[:, :2] * (sf / cf)
        hit_x = ox + off[:, 2:] * (cf / sf)
        # distance along the line of sight: |off| / cos(s), where cos(s) = |cos face| or |sin face|
        dist = np.abs(off) / np.concatenate([np.abs(cf), np.abs(cf), np.abs(sf), np.abs(sf)], axis=1)
    seen = visible & np.concatenate([np.abs(hit_y) <= hy, np.abs(hit_x) <= hx], axis=1)
    inside = (np.abs(ox) < hx) & (np.abs(oy) < hy)
    seen &= np.cumsum(seen, axis=1) <= np.where(inside, 1, 2)
    dist = np.where(seen, dist, _F32(0.0)).astype(_F32)
    s = s.astype(_F32)
    if exact:
        return seen, dist, _fix_dir(s)
    d2 = dist * dist
    d2 += _EPS2
    return seen, c.land.dist.take(c.land.index(d2)), _fix_dir(_quant(s, c.dir_q))


def compute_visual(state: WorldBatch, params: ServerParams, noise: NoiseConfig | None = None,
                   rng: np.random.Generator | None = None, due: np.ndarray | None = None,
                   worlds=None) -> VisualBatch:
    """Visual percepts of the due observers of the given worlds (all by default).

    due: (B, P) bool over the whole state (from `advance_view_phase`), None: every observer. worlds: indices
    of the worlds to compute (e.g. [b] for one world's messages), None: all. rng: the only source of
    randomness (needed with vision noise on)."""
    noise = noise or NoiseConfig()
    exact = not noise.vision
    if not exact and rng is None:
        raise ValueError('compute_visual needs an rng when vision noise is on')
    c = _consts(params)
    P = state.n_players
    wsel = None if worlds is None else np.asarray(worlds, np.intp).reshape(-1)

    def sel(a):
        return a if wsel is None else a[wsel]

    pos, vel, body, neck = sel(state.pos), sel(state.vel), sel(state.body), sel(state.neck)
    view, bpos, bvel = sel(state.view_width), sel(state.ball_pos), sel(state.ball_vel)
    Bw = pos.shape[0]
    due_m = np.ones((Bw, P), bool) if due is None else sel(np.asarray(due, bool))
    F = len(c.flag_names)

    # per observer, flattened (Bw * P,)
    px = np.ascontiguousarray(pos[..., 0], _F32)
    py = np.ascontiguousarray(pos[..., 1], _F32)
    pvx = np.ascontiguousarray(vel[..., 0], _F32)
    pvy = np.ascontiguousarray(vel[..., 1], _F32)
    face = (body + neck).astype(_F32)
    body = body.astype(_F32, copy=False)
    rows = np.flatnonzero(due_m.ravel())
    N = len(rows)
    full = N == Bw * P
    world_of = rows // P
    self_of = rows % P

    def obs(a):
        return a.reshape(-1)[rows]

    ox, oy, ovx, ovy, oface = obs(px), obs(py), obs(pvx), obs(pvy), obs(face)
    orad = oface * _DEG2RAD
    ocf, osf = np.cos(orad), np.sin(orad)
    ohw = c.half_width[obs(view)]

    alloc = np.empty if full else np.zeros
    shapes = {'flags': F, 'lines': 4, 'players': P}
    out = {}
    for group, n in shapes.items():
        for name, dt in (('seen', bool), ('dist', _F32), ('dir', _F32)):
            out[f'{group}_{name}'] = alloc((Bw * P, n), dt)
    for name in ('in_cone', 'team_known', 'unum_known'):
        out[f'players_{name}'] = alloc((Bw * P, P), bool)
    for name in ('dist_chg', 'dir_chg', 'body_dir', 'head_dir'):
        out[f'players_{name}'] = alloc((Bw * P, P), _F32)
    for name, dt in (('seen', bool), ('in_cone', bool), ('has_chg', bool), ('dist', _F32), ('dir', _F32),
                     ('dist_chg', _F32), ('dir_chg', _F32)):
        out[f'ball_{name}'] = alloc(Bw * P, dt)

    fx, fy = c.flag_x[None, :], c.flag_y[None, :]
    step = max(1, _CHUNK_ELEMENTS // (F + P + 1))
    for i0 in range(0, N, step):
        i1 = min(N, i0 + step)
        at = slice(i0, i1) if full else rows[i0:i1]
        R = i1 - i0
        x, y, vx, vy = ox[i0:i1, None], oy[i0:i1, None], ovx[i0:i1, None], ovy[i0:i1, None]
        cf, sf, hw, fc = ocf[i0:i1, None], osf[i0:i1, None], ohw[i0:i1, None], oface[i0:i1, None]
        wo = world_of[i0:i1]

        # flags
        dirs, cone, d2, dist, _ = _sight(fx - x, fy - y, cf, sf, hw, c, c.land, exact)
        out['flags_seen'][at], out['flags_dist'][at], out['flags_dir'][at] = cone, dist, dirs

        # ball
        dx, dy = bpos[wo, 0:1] - x, bpos[wo, 1:2] - y
        dirs, cone, d2, dist, k = _sight(dx, dy, cf, sf, hw, c, c.obj, exact)
        near = d2 <= c.vis2
        dchg, achg = _changes(dx, dy, bvel[wo, 0:1] - vx, bvel[wo, 1:2] - vy, d2, dist, c, exact)
        if exact:
            has_chg = cone
        else:
            has_chg = cone & (rng.random((R, 1), dtype=_F32) >= c.obj.ball_chg_thr.take(k))
        for name, v in (('seen', cone | near), ('in_cone', cone), ('has_chg', has_chg), ('dist', dist),
                        ('dir', dirs), ('dist_chg', dchg), ('dir_chg', achg)):
            out[f'ball_{name}'][at] = v[:, 0]

        # players
        tx, ty = px[wo], py[wo]
        dx, dy = tx - x, ty - y
        dirs, cone, d2, dist, k = _sight(dx, dy, cf, sf, hw, c, c.obj, exact)
        cone[np.arange(R), self_of[i0:i1]] = False
        seen = d2 <= c.vis2
        seen |= cone
        seen[np.arange(R), self_of[i0:i1]] = False
        dchg, achg = _changes(dx, dy, pvx[wo] - vx, pvy[wo] - vy, d2, dist, c, exact)
        if exact:
            team = unum = cone
        else:
            u = rng.random((R, P), dtype=_F32)
            team = u >= c.obj.team_thr.take(k)
            team &= cone
            unum = u >= c.obj.unum_thr.take(k)
            unum &= cone
        bdir = body[wo] - fc
        hdir = face[wo] - fc
        if not exact:
            _quant(bdir, c.dir_q)
            _quant(hdir, c.dir_q)
        for name, v in (('seen', seen), ('in_cone', cone), ('team_known', team), ('unum_known', unum),
                        ('dist', dist), ('dir', dirs), ('dist_chg', dchg), ('dir_chg', achg),
                        ('body_dir', _normalize(bdir)), ('head_dir', _normalize(hdir))):
            out[f'players_{name}'][at] = v

        # lines
        seen, dist, dirs = _lines(x, y, fc, cf, sf, c, exact)
        out['lines_seen'][at], out['lines_dist'][at], out['lines_dir'][at] = seen, dist, dirs

    shaped = {k: v.reshape((Bw, P) + v.shape[1:]) for k, v in out.items()}
    return VisualBatch(due=due_m, worlds=wsel, exact=exact, digits=None if exact else c.digits, **shaped)


# ---------------------------------------------------------------------------------------------------------
# the body percept

@dataclass
class BodySenseBatch:
    """sense_body of every player of B' worlds, as (B', P) arrays (counts (B', P, len(COUNT_NAMES)))."""

    worlds: np.ndarray | None
    stamina: np.ndarray      # float32, rounded to 1
    effort: np.ndarray       # float32
    recovery: np.ndarray     # float32
    capacity: np.ndarray     # float32
    speed: np.ndarray        # float32, |v| quantised to body_speed_quantize
    speed_dir: np.ndarray    # float32, direction of v relative to the face, rounded to 1 degree; 0 at rest
    head_angle: np.ndarray   # float32, neck angle relative to the body, rounded to 1 degree
    view_width: np.ndarray   # int8, NARROW / NORMAL / WIDE
    counts: np.ndarray       # int32
    digits: dict

    def row(self, b: int) -> int:
        return VisualBatch.row(self, b)  # same rule


def body_sense(state: WorldBatch, params: ServerParams, worlds=None) -> BodySenseBatch:
    """The body percept of every player (of the given worlds, all by default). Always quantised (the
    server's sense_body), whatever NoiseConfig says."""
    c = _consts(params)
    wsel = None if worlds is None else np.asarray(worlds, np.intp).reshape(-1)

    def sel(a):
        return a if wsel is None else a[wsel]

    vel, body, neck = sel(state.vel), sel(state.body), sel(state.neck)
    vx, vy = vel[..., 0], vel[..., 1]
    q = _F32(params.body_speed_quantize)
    speed = np.rint(np.sqrt(vx * vx + vy * vy) / q) * q
    sdir = np.rint(np.arctan2(vy, vx) * _RAD2DEG - (body + neck))
    sdir = np.where(speed == 0.0, _F32(0.0), _normalize(sdir)).astype(_F32)
    return BodySenseBatch(
        worlds=wsel, stamina=np.rint(sel(state.stamina)), effort=sel(state.effort).copy(),
        recovery=sel(state.recovery).copy(), capacity=sel(state.capacity).copy(), speed=speed.astype(_F32),
        speed_dir=sdir, head_angle=np.rint(neck).astype(_F32), view_width=sel(state.view_width).copy(),
        counts=sel(state.counts).copy(), digits=c.digits)


# ---------------------------------------------------------------------------------------------------------
# messages

def _floats(a: np.ndarray, digits: int | None) -> list:
    """float32 array -> python floats, quantised ones rounded to their grid (8.2, not 8.199999809)."""
    a = a.astype(np.float64)
    return (a if digits is None else np.round(a, digits)).tolist()


def percept_messages(state: WorldBatch, visual: VisualBatch, body: BodySenseBatch, b: int,
                     play_mode_name: str, heard: dict[int, tuple[Heard, ...]] | None = None,
                     players=None) -> list[Percept]:
    """The il_msgs_py Percept of each player of world b (all players in index order, or those listed):
    see is None for players whose visual is not due; hear from `heard` (player index -> messages)."""
    heard = heard or {}
    P = state.n_players
    players = range(P) if players is None else [int(p) for p in players]
    vr, br = visual.row(b), body.row(b)
    dg = visual.digits or {}
    dd, ad, cd, xd = dg.get('dist'), dg.get('dir'), dg.get('dist_chg'), dg.get('dir_chg')
    side_names, unums = state.side.tolist(), state.unum.tolist()
    cycle = int(state.cycle[b])

    # body, for every player of the world at once
    bd = body.digits
    stamina = _floats(body.stamina[br], 0)
    effort, recovery = _floats(body.effort[br], 6), _floats(body.recovery[br], 6)
    capacity = _floats(body.capacity[br], 3)
    speed, sdir = _floats(body.speed[br], bd['speed']), _floats(body.speed_dir[br], 0)
    head = _floats(body.head_angle[br], 0)
    views, counts = body.view_width[br].tolist(), body.counts[br].tolist()

    due = visual.due[vr].tolist()
    wanted = [p for p in players if due[p]]
    sees = {}
    if wanted:
        sees = _visuals(visual, vr, wanted, side_names, unums, dd, ad, cd, xd)

    result = []
    for p in players:
        bs = BodySense(stamina=stamina[p], effort=effort[p], recovery=recovery[p], capacity=capacity[p],
                       speed=speed[p], speed_dir=sdir[p], head_angle=head[p], view_width=VIEW_WIDTHS[views[p]],
                       counts=dict(zip(COUNT_NAMES, counts[p])))
        result.append(Percept(cycle=cycle, side=SIDE_NAMES[side_names[p]], unum=unums[p], play_mode=play_mode_name,
                              body=bs, see=sees.get(p), hear=tuple(heard.get(p, ()))))
    return result


def percept_message(state: WorldBatch, visual: VisualBatch, body: BodySenseBatch, b: int, p: int,
                    play_mode_name: str, heard: tuple[Heard, ...] = ()) -> Percept:
    """The Percept of player index p of world b alone."""
    return percept_messages(state, visual, body, b, play_mode_name, {p: heard}, players=[p])[0]


def _visuals(v: VisualBatch, r: int, obs: list[int], side_names, unums, dd, ad, cd, xd) -> dict[int, Visual]:
    """Visual messages of observers obs of visual row r."""
    o = np.asarray(obs, np.intp)

    def pick(mask):
        """Observer and object indices of the set entries of mask[r, obs] (observer-major)."""
        i, j = np.nonzero(mask[r, o])
        return o[i], j

    # flags
    fo, fj = pick(v.flags_seen)
    f_dist, f_dir = _floats(v.flags_dist[r, fo, fj], dd), _floats(v.flags_dir[r, fo, fj], ad)
    flags = {p: [] for p in obs}
    names = FLAG_NAMES
    for p, j, d, a in zip(fo.tolist(), fj.tolist(), f_dist, f_dir):
        flags[p].append(SeenMarker(name=names[j], dist=d, dir=a))
    # lines
    lo, lj = pick(v.lines_seen)
    l_dist, l_dir = _floats(v.lines_dist[r, lo, lj], dd), _floats(v.lines_dir[r, lo, lj], ad)
    lines = {p: [] for p in obs}
    for p, j, d, a in zip(lo.tolist(), lj.tolist(), l_dist, l_dir):
        lines[p].append(SeenMarker(name=LINE_NAMES[j], dist=d, dir=a))
    # players
    po, pj = pick(v.players_seen)
    sel = (r, po, pj)
    cols = [_floats(v.players_dist[sel], dd), _floats(v.players_dir[sel], ad),
            _floats(v.players_dist_chg[sel], cd), _floats(v.players_dir_chg[sel], xd),
            _floats(v.players_body_dir[sel], ad), _floats(v.players_head_dir[sel], ad),
            v.players_in_cone[sel].tolist(), v.players_team_known[sel].tolist(),
            v.players_unum_known[sel].tolist()]
    seen = {p: [] for p in obs}
    for p, j, d, a, dc, ac, bd, hd, cone, team, unum in zip(po.tolist(), pj.tolist(), *cols):
        if unum:
            sp = SeenPlayer(dist=d, dir=a, side=SIDE_NAMES[side_names[j]], unum=unums[j], distchg=dc, dirchg=ac,
                            body_dir=bd, head_dir=hd, in_cone=cone)
        else:
            sp = SeenPlayer(dist=d, dir=a, side=SIDE_NAMES[side_names[j]] if team else None, unum=None,
                            distchg=None, dirchg=None, body_dir=None, head_dir=None, in_cone=cone)
        seen[p].append(sp)
    # ball
    bsel = (r, o)
    bcols = [v.ball_seen[bsel].tolist(), v.ball_in_cone[bsel].tolist(), v.ball_has_chg[bsel].tolist(),
             _floats(v.ball_dist[bsel], dd), _floats(v.ball_dir[bsel], ad),
             _floats(v.ball_dist_chg[bsel], cd), _floats(v.ball_dir_chg[bsel], xd)]
    result = {}
    for p, bseen, cone, chg, d, a, dc, ac in zip(obs, *bcols):
        ball = None
        if bseen:
            ball = SeenBall(dist=d, dir=a, distchg=dc if chg else None, dirchg=ac if chg else None, in_cone=cone)
        result[p] = Visual(ball=ball, players=tuple(seen[p]), flags=tuple(flags[p]), lines=tuple(lines[p]))
    return result
