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

Randomness only from the `rng` passed in, so one seed gives identical percepts (the random decisions use
15-bit uniform integers from rng.bit_generator: probabilities are resolved to 1/32768). Distances are quantised with a
lookup table from k = rint(ln(d) / q) to Q(exp(k q), dist_quantize) (no exp per object); float32 arithmetic may
differ from the server's double precision only for distances within ~1e-6 of a quantisation boundary.
"""
from __future__ import annotations

import functools
import threading
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from il_msgs_py.contract import PLAY_MODES
from il_msgs_py.messages import BodySense, Heard, Percept, SeenBall, SeenMarker, SeenPlayer, Visual

from .params import NoiseConfig, ServerParams
from .state import COUNT_NAMES, SIDE_NAMES, VIEW_WIDTHS, WorldBatch

__all__ = ['VisualBatch', 'BodySenseBatch', 'visual_due', 'advance_view_phase', 'compute_visual',
           'body_sense', 'percept_messages', 'FLAG_NAMES', 'LINE_NAMES']

_F32 = np.float32
_RAD2DEG = _F32(180.0 / np.pi)
_DEG2RAD = _F32(np.pi / 180.0)
_EPS2 = _F32(1e-20)        # added to squared distances of ball and players (the server adds EPS to d): no 0/0
_CHUNK_ELEMENTS = 24576    # observer rows x objects per chunk: keeps the working set in the CPU's L2 cache

_DEFAULT_FIELD = ServerParams().field
FLAG_NAMES: tuple[str, ...] = tuple(_DEFAULT_FIELD.flags())   # order of the F axis of VisualBatch.flags_*
LINE_NAMES: tuple[str, ...] = ('l l', 'l r', 'l t', 'l b')    # order of the 4-axis of VisualBatch.lines_*


# ---------------------------------------------------------------------------------------------------------
# constants derived from the parameters (cached per ServerParams)

class _DistTable:
    """k = rint(ln(d) / q) -> Q(exp(k q), dist_quantize), and the identity-loss thresholds of that distance.

    Entry j is k = kmin + j. Below kmin every distance quantises to 0 (exp(k q) < dist_quantize / 2), so
    clipping there is exact; the top covers distances up to 1e6 m."""

    def __init__(self, q: float, params: ServerParams):
        dq = params.dist_quantize
        self.kmin = int(np.floor(np.log(dq * 0.1) / q))
        kmax = int(np.ceil(np.log(1e6) / q))
        k = np.arange(self.kmin, kmax + 1, dtype=np.float64)
        dist = np.rint(np.exp(k * q) / dq) * dq
        self.dist = dist.astype(_F32)
        self.scale = _F32(0.5 / q)              # applied to ln(d^2)
        # rint and the cast to an index in one float add: x + 2^23 rounds x to an integer (half to even, as
        # rint) and leaves it in the low mantissa bits; below the table the result falls under 2^23 and its
        # bits under _MAGIC_BITS, a negative index that take(mode='clip') maps to entry 0 (distance 0).
        self.magic = _F32(2.0 ** 23 - self.kmin)

        def prob(far, too_far):
            return np.clip((dist - far) / (too_far - far), 0.0, 1.0)

        p_unum = prob(params.unum_far_length, params.unum_too_far_length)
        p_team = prob(params.team_far_length, params.team_too_far_length)
        # One uniform u per seen player decides both: team known iff u >= p_team; given that (u uniform on
        # [p_team, 1)), number known iff u >= p_team + p_unum (1 - p_team), i.e. with probability 1 - p_unum.
        # As thresholds for 15-bit uniform integers (_uniform15): known iff u >= rint(p * 32768); p = 1 gives
        # 32768, which no u reaches, p = 0 gives 0, which every u does.
        def thr(prob):
            return np.rint(prob * 32768.0).astype(np.uint16)

        self.team_thr = thr(p_team)
        self.unum_thr = thr(1.0 - (1.0 - p_team) * (1.0 - p_unum))
        self.ball_chg_thr = thr(p_unum)   # the ball's changes are dropped with the unum probability

    def lookup(self, d2: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Quantised distances of squared distances d2 into out; returns the table indices (int32, may lie
        outside the table: use take(mode='clip')). Overwrites d2."""
        t = np.log(d2, out=d2)
        t *= self.scale
        t += self.magic
        idx = t.view(np.int32)
        idx -= _MAGIC_BITS
        np.take(self.dist, idx, out=out, mode='clip')
        return idx


_MAGIC_BITS = np.int32(0x4B000000)   # the bits of float32 2^23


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
    reports s -/+ 90 instead, the direction of the line itself; a bridge to it would convert.) A player inside
    the pitch sees at most 1 line, outside it at most 2: the first seen in l, r, t, b order.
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
    _store: object = field(default=None, repr=False, compare=False)  # the arrays, for compute_visual(out=)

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
    """Angles into (-180, 180] (a new float32 array)."""
    return _wrap360(np.array(a, _F32))


def _wrap360(a: np.ndarray) -> np.ndarray:
    """In place: angles into (-180, 180] (a += 360 floor((180 - a) / 360), branch-free)."""
    n = np.subtract(_F32(180.0), a)
    n *= _F32(1.0 / 360.0)
    np.floor(n, out=n)
    n *= _F32(360.0)
    a += n
    return a


def _quant(x: np.ndarray, q: np.float32, out: np.ndarray | None = None) -> np.ndarray:
    """Q(x, q) = rint(x / q) * q, in place (or into out)."""
    out = x if out is None else out
    if q == 1.0:
        return np.rint(x, out=out)
    np.divide(x, q, out=out)
    np.rint(out, out=out)
    out *= q
    return out


def _less_half_width(absang: np.ndarray, hw: np.ndarray, out: np.ndarray) -> np.ndarray:
    """out = absang < hw (hw (R, 1) or (R,)); against a scalar when the chunk has one view width (faster)."""
    h0 = hw.flat[0]
    if (hw == h0).all():
        return np.less(absang, h0, out=out)
    return np.less(absang, hw, out=out)


_OUT_NAMES = tuple(f'{g}_{n}' for g, ns in (
    ('flags', ('seen', 'dist', 'dir')), ('lines', ('seen', 'dist', 'dir')),
    ('ball', ('seen', 'in_cone', 'has_chg', 'dist', 'dir', 'dist_chg', 'dir_chg')),
    ('players', ('seen', 'in_cone', 'team_known', 'unum_known', 'dist', 'dir', 'dist_chg', 'dir_chg',
                 'body_dir', 'head_dir'))) for n in ns)


class _Out:
    """The percept arrays of observer rows (each its own contiguous array: strided outputs slow every
    operation down more than separate gathers cost)."""

    def __init__(self, arrays: dict):
        self.__dict__.update(arrays)

    @classmethod
    def new(cls, lead: tuple, F: int, P: int) -> '_Out':
        width = {'flags': (F,), 'lines': (4,), 'ball': (), 'players': (P,)}
        return cls({name: np.empty(lead + width[name.split('_')[0]],
                                   bool if name.endswith(('seen', 'in_cone', 'has_chg', 'known')) else _F32)
                    for name in _OUT_NAMES})

    def rows(self, n: int) -> '_Out':
        """The first n rows (views)."""
        return _Out({k: getattr(self, k)[:n] for k in _OUT_NAMES})

    def flat(self) -> '_Out':
        """Views with the (B, P) leading axes merged into one."""
        return _Out({k: (a := getattr(self, k)).reshape((-1,) + a.shape[2:]) for k in _OUT_NAMES})


_SCRATCH = threading.local()   # per thread: compact rows of partial batches (never handed out)


def _scratch(n: int, F: int, P: int) -> _Out:
    """n compact rows (reused between calls of this thread)."""
    cache = getattr(_SCRATCH, 'outs', None)
    if cache is None:
        cache = _SCRATCH.outs = {}
    have = cache.get((F, P))
    if have is None or len(have.flags_seen) < n:
        have = cache[(F, P)] = _Out.new((max(n, 2 * len(have.flags_seen) if have else n),), F, P)
    return have.rows(n)



def _changes(dx, dy, rvx, rvy, inv, dist, c: _Consts, exact: bool, out_dist, out_dir):
    """calcVel of objects at offset (dx, dy) moving at (rvx, rvy) relative to the observer, inv = 1 / |d|^2:
    dist_chg = d' Q((v.e)/d, dist_chg_quantize), dir_chg = Q(deg((e_x v_y - e_y v_x)/d), dir_chg_quantize)."""
    radial = np.multiply(rvx, dx, out=out_dist)
    t = np.multiply(rvy, dy)
    radial += t
    radial *= inv                       # (v . e) / d
    turn = np.multiply(rvy, dx, out=out_dir)
    np.multiply(rvx, dy, out=t)
    turn -= t
    turn *= inv
    turn *= _RAD2DEG                    # deg((e_x v_y - e_y v_x) / d), counter-clockwise positive
    if not exact:
        _quant(radial, c.dist_chg_q)
        _quant(turn, c.dir_chg_q)
    radial *= dist                      # exact: v . e
    return radial, turn


def _sight(dx, dy, fc, hw, c: _Consts, exact: bool, out_dir, out_cone):
    """Direction relative to the face (into out_dir, in (-180, 180]) and the cone mask (into out_cone) of
    objects at offset (dx, dy) from observers whose face direction is fc (in (-180, 180])."""
    rel = np.arctan2(dy, dx)
    rel *= _RAD2DEG
    rel -= fc
    _wrap360(rel)
    if exact:
        np.copyto(out_dir, rel)
    else:
        _quant(rel, c.dir_q, out=out_dir)
        _fix_dir(out_dir)
    _less_half_width(np.abs(rel, out=rel), hw, out_cone)
    return out_dir


def _lines(ox, oy, fc, cf, sf, c: _Consts, exact: bool, o: _Out):
    """Seen, dist, dir of the boundary lines (into o.lines_*, (N, 4)). Inside the pitch the one line seen is
    the one the line of sight leaves the pitch through (the vertical one at a corner, first in the server's
    l, r, t, b order), which is what the server's rule gives there; outside, the server's rule itself."""
    hx, hy = _F32(c.hx), _F32(c.hy)
    inside = (np.abs(ox) < hx) & (np.abs(oy) < hy)
    names = ('lines_seen', 'lines_dist', 'lines_dir')
    if not inside.all():
        out_rows = np.flatnonzero(~inside)
        sub = _Out({k: np.empty((len(out_rows), 4), getattr(o, k).dtype) for k in names})
        _lines_general(*(a[out_rows] for a in (ox, oy, fc, cf, sf)), c, exact, sub)
    with np.errstate(divide='ignore', invalid='ignore', over='ignore'):   # (rows outside: replaced below)
        _lines_inside(ox, oy, fc, cf, sf, hx, hy, c, exact, o)
    if not inside.all():
        for k in names:
            getattr(o, k)[out_rows] = getattr(sub, k)


def _lines_inside(ox, oy, fc, cf, sf, hx, hy, c: _Consts, exact: bool, o: _Out):
    """_lines for observers inside the pitch: the line the line of sight leaves it through."""
    # distance along the line of sight to the vertical line on the side it faces, (+-hx - ox) / cos(face)
    # with the sign of cos(face) (+inf when parallel), and likewise to the horizontal one
    dv = np.copysign(hx, cf)
    dv -= ox
    dv /= cf
    dh = np.copysign(hy, sf)
    dh -= oy
    dh /= sf
    vert = dv <= dh
    right, top = cf > 0.0, sf > 0.0
    j = np.where(vert, np.where(right, np.int8(1), np.int8(0)), np.where(top, np.int8(2), np.int8(3)))
    normal = np.where(vert, np.where(right, _F32(0.0), _F32(180.0)), np.where(top, _F32(90.0), _F32(-90.0)))
    dist = np.where(vert, dv, dh)
    s = _wrap360(normal - fc)
    if not exact:
        d2 = dist * dist
        c.land.lookup(d2, dist)
        _fix_dir(_quant(s, c.dir_q))
    seen = np.equal(j[:, None], np.arange(4, dtype=np.int8), out=o.lines_seen)
    np.multiply(dist[:, None], seen, out=o.lines_dist)
    np.multiply(s[:, None], seen, out=o.lines_dir)


def _lines_general(ox, oy, fc, cf, sf, c: _Consts, exact: bool, o: _Out):
    """Seen, dist, dir of the boundary lines l, r, t, b (into o.lines_*) for observers at (ox, oy) (N,) facing
    fc (degrees in (-180, 180], with cos and sin cf, sf), by the server's rule, one line at a time."""
    hx, hy = _F32(c.hx), _F32(c.hy)
    inside = (np.abs(ox) < hx) & (np.abs(oy) < hy)
    count = np.zeros(ox.shape, np.int8)
    cap = np.where(inside, np.int8(1), np.int8(2))   # lines a player may see: 1 inside the pitch, else 2
    with np.errstate(divide='ignore', invalid='ignore', over='ignore'):
        tan, cot = sf / cf, cf / sf
    acf, asf = np.abs(cf), np.abs(sf)
    # (signed offset from the observer to the line along its normal axis, True for a vertical line, whether
    # the observer standing exactly on the line counts as inside); the normal towards the line points +axis
    # where off > 0, -axis where off < 0, and at off == 0 outwards (the server's outward normal)
    specs = ((-hx - ox, True, False), (hx - ox, True, True), (hy - oy, False, True), (-hy - oy, False, False))
    for j, (off, vertical, zero_positive) in enumerate(specs):
        positive = off >= 0.0 if zero_positive else off > 0.0
        # visible iff the angle s between the line of sight and the normal is within +-90 degrees
        facing = cf if vertical else sf
        visible = np.where(positive, facing > 0.0, facing < 0.0)
        with np.errstate(invalid='ignore', over='ignore'):
            if vertical:   # the line of sight meets x = X at y = oy + off tan(face)
                hit = np.abs(oy + off * tan) <= hy
            else:          # and y = Y at x = ox + off cot(face)
                hit = np.abs(ox + off * cot) <= hx
        seen = visible & hit
        seen &= count < cap
        count += seen
        o.lines_seen[:, j] = seen
        # the normal's direction: vertical lines 0 (+x) or 180, horizontal ones 90 (+y) or -90
        if vertical:
            normal = np.where(positive, _F32(0.0), _F32(180.0))
        else:
            normal = np.where(positive, _F32(90.0), _F32(-90.0))
        s = _wrap360(normal - fc)
        # distance along the line of sight: |off| / cos(s), cos(s) = |cos face| (vertical) or |sin face|
        with np.errstate(divide='ignore', invalid='ignore'):
            dist = np.abs(off) / (acf if vertical else asf)
        dist[~seen] = 0.0
        if exact:
            o.lines_dist[:, j] = dist
            o.lines_dir[:, j] = s
        else:
            dist *= dist
            q = np.empty_like(dist)
            with np.errstate(divide='ignore'):   # ln 0 for the lines not seen: index below the table, 0
                c.land.lookup(dist, q)
            o.lines_dist[:, j] = q
            o.lines_dir[:, j] = _fix_dir(_quant(s, c.dir_q))


def _uniform15(rng: np.random.Generator, shape) -> np.ndarray:
    """Uniform integers 0..32767 (uint16) from rng's bit generator: 4 per raw 64-bit draw, 3x faster than
    rng.random. Compared with thresholds rint(p * 32768) they decide with probability p to 1/32768."""
    n = int(np.prod(shape))
    u = rng.bit_generator.random_raw((n + 3) // 4).view(np.uint16)[:n].reshape(shape)
    u >>= 1
    return u


def _players(tgt, me, notself, o: _Out, i0: int, i1: int, shape, c: _Consts, exact: bool, rng):
    """The players seen by observer rows i0:i1 into o.players_*. tgt: the targets' x, y, vx, vy, body, face;
    me: the observers' x, y, vx, vy, half width, face; both broadcastable to `shape`,
    which o's rows i0:i1 are reshaped to; notself: False where observer and target are the same player."""
    tx, ty, tvx, tvy, tbody, tface = tgt
    x, y, vx, vy, hw, fc = me

    def out(name):
        v = getattr(o, f'players_{name}')[i0:i1].view()
        v.shape = shape   # a view, never a copy (raises if impossible)
        return v

    dx, dy = np.subtract(tx, x), np.subtract(ty, y)
    cone = out('in_cone')
    _sight(dx, dy, fc, hw, c, exact, out('dir'), cone)
    cone &= notself
    d2 = np.multiply(dx, dx)
    d2 += dy * dy
    d2 += _EPS2
    seen = np.less_equal(d2, c.vis2, out=out('seen'))
    seen &= notself
    seen |= cone
    rvx, rvy = np.subtract(tvx, vx), np.subtract(tvy, vy)
    inv = np.reciprocal(d2)
    dist = out('dist')
    if exact:
        np.sqrt(d2, out=dist)
        np.copyto(out('team_known'), cone)
        np.copyto(out('unum_known'), cone)
    else:
        k = c.obj.lookup(d2, dist)   # d2 is gone after this
        u = _uniform15(rng, shape)
        thr = c.obj.team_thr.take(k, mode='clip')
        team = np.greater_equal(u, thr, out=out('team_known'))
        team &= cone
        c.obj.unum_thr.take(k, out=thr, mode='clip')
        unum = np.greater_equal(u, thr, out=out('unum_known'))
        unum &= cone
    _changes(dx, dy, rvx, rvy, inv, dist, c, exact, out('dist_chg'), out('dir_chg'))
    for src, name in ((tbody, 'body_dir'), (tface, 'head_dir')):
        a = np.subtract(src, fc, out=out(name))
        if not exact:
            _quant(a, c.dir_q)
        _wrap360(a)


def compute_visual(state: WorldBatch, params: ServerParams, noise: NoiseConfig | None = None,
                   rng: np.random.Generator | None = None, due: np.ndarray | None = None,
                   worlds=None, out: VisualBatch | None = None) -> VisualBatch:
    """Visual percepts of the due observers of the given worlds (all by default).

    due: (B, P) bool over the whole state (from `advance_view_phase`), None: every observer. worlds: indices
    of the worlds to compute (e.g. [b] for one world's messages), None: all. rng: the only source of
    randomness (needed with vision noise on). Only due observers are computed; the others' rows are empty.
    out: a VisualBatch of the same shape whose arrays are overwritten and returned (saves allocating ~0.5 MB
    per 11v11 world each call); the old values are gone then."""
    noise = noise or NoiseConfig()
    exact = not noise.vision
    if not exact and rng is None:
        raise ValueError('compute_visual needs an rng when vision noise is on')
    c = _consts(params)
    P = state.n_players
    F = len(c.flag_names)
    wsel = None if worlds is None else np.asarray(worlds, np.intp).reshape(-1)

    def sel(a):
        return a if wsel is None else a[wsel]

    pos, vel, view = sel(state.pos), sel(state.vel), sel(state.view_width)
    bpos, bvel = sel(state.ball_pos), sel(state.ball_vel)
    Bw = pos.shape[0]
    due_m = np.ones((Bw, P), bool) if due is None else sel(np.asarray(due, bool))
    # per player of the computed worlds, (Bw, P)
    px = np.ascontiguousarray(pos[..., 0], _F32)
    py = np.ascontiguousarray(pos[..., 1], _F32)
    pvx = np.ascontiguousarray(vel[..., 0], _F32)
    pvy = np.ascontiguousarray(vel[..., 1], _F32)
    pbody = _normalize(sel(state.body).astype(_F32))
    pface = _normalize(sel(state.body) + sel(state.neck)).astype(_F32)
    # the observer rows: (N,) each
    rows = np.flatnonzero(due_m.ravel())
    N = len(rows)
    full = N == Bw * P
    world_of = rows // P
    self_of = rows % P

    def obs(a):
        return a.reshape(-1) if full else a.reshape(-1)[rows]

    ox, oy, ovx, ovy, oface = obs(px), obs(py), obs(pvx), obs(pvy), obs(pface)
    orad = oface * _DEG2RAD
    ocf, osf = np.cos(orad), np.sin(orad)
    ohw = c.half_width[obs(view)]
    if out is not None and out.flags_seen.shape == (Bw, P, F) and out.players_seen.shape == (Bw, P, P):
        dense = out._store
    else:
        dense, out = _Out.new((Bw, P), F, P), None
    # all due: computed straight into the result; else into compact rows, then gathered into it
    store = dense.flat() if full else _scratch(N + 1, F, P)
    if N == 0:
        return _visual_batch(store, dense, rows, Bw, P, due_m, wsel, exact, c, out)
    o = store if full else store.rows(N)
    col = (slice(None), None)
    X, Y, VX, VY, HW, FC = ox[col], oy[col], ovx[col], ovy[col], ohw[col], oface[col]

    with np.errstate(divide='ignore', invalid='ignore', over='ignore'):
        # flags: (lx, ly) = the flag in the observer's face frame, as one small matrix product per chunk
        A = np.empty((N, 6), _F32)
        A[:, 0], A[:, 1], A[:, 2] = ocf, osf, -(ox * ocf + oy * osf)
        A[:, 3], A[:, 4], A[:, 5] = -osf, ocf, ox * osf - oy * ocf
        Fm = np.stack([c.flag_x, c.flag_y, np.ones(F, _F32)])
        step = max(1, _CHUNK_ELEMENTS // F)
        lx_buf, ly_buf, t_buf = (np.empty((min(step, N), F), _F32) for _ in range(3))
        for i0 in range(0, N, step):
            i1 = min(N, i0 + step)
            R = i1 - i0
            lx, ly, t = lx_buf[:R], ly_buf[:R], t_buf[:R]
            np.matmul(A[i0:i1, 0:3], Fm, out=lx)
            np.matmul(A[i0:i1, 3:6], Fm, out=ly)
            d2 = np.multiply(lx, lx, out=t)
            d2 += ly * ly
            if exact:
                np.sqrt(d2, out=o.flags_dist[i0:i1])
            else:
                c.land.lookup(d2, o.flags_dist[i0:i1])
            ang = np.arctan2(ly, lx, out=ly)
            ang *= _RAD2DEG
            # no -180 fix: a flag in the cone has |dir| < 90 (values outside the cone are unspecified)
            if exact:
                np.copyto(o.flags_dir[i0:i1], ang)
            else:
                _quant(ang, c.dir_q, out=o.flags_dir[i0:i1])
            _less_half_width(np.abs(ang, out=ang), HW[i0:i1], o.flags_seen[i0:i1])

        # players, [observer row, target]: whole worlds as (worlds, observer, target) broadcasts when every
        # observer is due (no gathers), else the rows' targets gathered
        if full:
            nb = max(1, _CHUNK_ELEMENTS // (P * P))
            notself = ~np.eye(P, dtype=bool)
            for b0 in range(0, Bw, nb):
                b1 = min(Bw, b0 + nb)
                i0, i1, sh = b0 * P, b1 * P, (b1 - b0, P, 1)
                tgt = [a[b0:b1, None, :] for a in (px, py, pvx, pvy, pbody, pface)]
                me = [a[i0:i1].reshape(sh) for a in (X, Y, VX, VY, HW, FC)]
                _players(tgt, me, notself, o, i0, i1, (b1 - b0, P, P), c, exact, rng)
        else:
            step = max(1, _CHUNK_ELEMENTS // max(P, 8))
            cols = np.arange(P)
            for i0 in range(0, N, step):
                i1 = min(N, i0 + step)
                wo = world_of[i0:i1]
                tgt = [a[wo] for a in (px, py, pvx, pvy, pbody, pface)]
                me = [a[i0:i1] for a in (X, Y, VX, VY, HW, FC)]
                notself = cols != self_of[i0:i1, None]
                _players(tgt, me, notself, o, i0, i1, (i1 - i0, P), c, exact, rng)

        # ball: every row at once
        dx = bpos[world_of, 0] - ox
        dy = bpos[world_of, 1] - oy
        _sight(dx, dy, oface, ohw, c, exact, o.ball_dir, o.ball_in_cone)
        d2 = dx * dx
        d2 += dy * dy
        d2 += _EPS2
        np.less_equal(d2, c.vis2, out=o.ball_seen)
        o.ball_seen |= o.ball_in_cone
        rvx, rvy = bvel[world_of, 0] - ovx, bvel[world_of, 1] - ovy
        inv = np.reciprocal(d2)
        if exact:
            np.sqrt(d2, out=o.ball_dist)
            o.ball_has_chg[:] = o.ball_in_cone
        else:
            k = c.obj.lookup(d2, o.ball_dist)
            np.greater_equal(_uniform15(rng, N), c.obj.ball_chg_thr.take(k, mode='clip'), out=o.ball_has_chg)
            o.ball_has_chg &= o.ball_in_cone
        _changes(dx, dy, rvx, rvy, inv, o.ball_dist, c, exact, o.ball_dist_chg, o.ball_dir_chg)

        # lines: every row at once
        _lines(ox, oy, oface, ocf, osf, c, exact, o)

    return _visual_batch(store, dense, rows, Bw, P, due_m, wsel, exact, c, out)


def _visual_batch(o: _Out, dense: _Out, rows, Bw, P, due_m, wsel, exact, c, out) -> VisualBatch:
    """The VisualBatch of dense; when o holds compact rows (N computed + 1 empty), they are gathered into
    dense first, the rows not computed from the empty one (masks False, values 0)."""
    N = len(rows)
    if N == 0:   # nothing due: clear the masks, the values are unspecified
        for name in _OUT_NAMES:
            a = getattr(dense, name)
            if a.dtype == bool:
                a.fill(False)
    elif N != Bw * P:
        src = np.full(Bw * P, N, np.intp)
        src[rows] = np.arange(N)
        flat = dense.flat()
        for name in _OUT_NAMES:
            a = getattr(o, name)
            a[N] = 0
            np.take(a, src, axis=0, out=getattr(flat, name), mode='clip')
    digits = None if exact else c.digits
    if out is None:
        out = VisualBatch(due=due_m, worlds=wsel, exact=exact, digits=digits,
                          **{name: getattr(dense, name) for name in _OUT_NAMES})
        out._store = dense
    else:
        out.due, out.worlds, out.exact, out.digits = due_m, wsel, exact, digits
    return out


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
    if digits is not None:
        a = np.round(a, digits)
        a += 0.0   # -0.0 -> 0.0
    return a.tolist()


def percept_messages(state: WorldBatch, visual: VisualBatch, body: BodySenseBatch,
                     players: dict[int, list[int] | None],
                     heard: dict[tuple[int, int], Sequence[Heard]] | None = None) -> dict[tuple[int, int], Percept]:
    """The il_msgs_py Percept of each listed player of each listed world: players maps a world to its player
    indices (None: all, in index order); returns {(world, player): percept} in that order. see is None for
    players whose visual is not due; hear from `heard` ((world, player) -> messages). The numbers of every
    world are converted in one call per kind: rounding is elementwise, so a percept is the same whichever
    others are made with it, and a trainer's batch of worlds costs a few numpy calls, not a few per world."""
    heard = heard or {}
    P = state.n_players
    players = {int(b): range(P) if ps is None else [int(p) for p in ps] for b, ps in players.items()}
    worlds = list(players)
    dg = visual.digits or {}
    dd, ad, cd, xd = dg.get('dist'), dg.get('dir'), dg.get('dist_chg'), dg.get('dir_chg')
    side_names, unums = state.side.tolist(), state.unum.tolist()

    # body, for every player of the worlds at once: [world][player]
    br = [body.row(b) for b in worlds]
    bd = body.digits
    stamina = _floats(body.stamina[br], 0)
    effort, recovery = _floats(body.effort[br], 6), _floats(body.recovery[br], 6)
    capacity = _floats(body.capacity[br], 3)
    speed, sdir = _floats(body.speed[br], bd['speed']), _floats(body.speed_dir[br], 0)
    head = _floats(body.head_angle[br], 0)
    views, counts = body.view_width[br].tolist(), body.counts[br].tolist()

    # the observers whose visual is due: (world, player) pairs and their visual rows
    vr = [visual.row(b) for b in worlds]
    due = visual.due[vr].tolist()
    due_pairs = [(w, p) for w, b in enumerate(worlds) for p in players[b] if due[w][p]]
    observers = [(worlds[w], p) for w, p in due_pairs]
    rows = [vr[w] for w, _ in due_pairs]
    sees = _visuals(visual, rows, observers, side_names, unums, dd, ad, cd, xd) if observers else {}

    result = {}
    for w, b in enumerate(worlds):
        cycle, play_mode = int(state.cycle[b]), PLAY_MODES[state.play_mode[b]]
        for p in players[b]:
            bs = BodySense(stamina=stamina[w][p], effort=effort[w][p], recovery=recovery[w][p],
                           capacity=capacity[w][p], speed=speed[w][p], speed_dir=sdir[w][p], head_angle=head[w][p],
                           view_width=VIEW_WIDTHS[views[w][p]], counts=dict(zip(COUNT_NAMES, counts[w][p])))
            result[(b, p)] = Percept(cycle=cycle, side=SIDE_NAMES[side_names[p]], unum=unums[p], play_mode=play_mode,
                                     body=bs, see=sees.get((b, p)), hear=tuple(heard.get((b, p), ())))
    return result


def _visuals(v: VisualBatch, rows: list[int], observers: list[tuple[int, int]], side_names, unums,
             dd, ad, cd, xd) -> dict[tuple[int, int], Visual]:
    """Visual messages of the observers ((world, player) pairs), the i-th on visual row rows[i]."""
    r = np.asarray(rows, np.intp)
    o = np.asarray([p for _, p in observers], np.intp)

    def pick(mask):
        """Observer numbers (into observers) and object indices of the set entries of mask (observer-major),
        and the index tuple of their values."""
        i, j = np.nonzero(mask[r, o])
        return i.tolist(), j.tolist(), (r[i], o[i], j)

    # flags
    fi, fj, sel = pick(v.flags_seen)
    f_dist, f_dir = _floats(v.flags_dist[sel], dd), _floats(v.flags_dir[sel], ad)
    flags = [[] for _ in observers]
    names = FLAG_NAMES
    for i, j, d, a in zip(fi, fj, f_dist, f_dir):
        flags[i].append(SeenMarker(name=names[j], dist=d, dir=a))
    # lines
    li, lj, sel = pick(v.lines_seen)
    l_dist, l_dir = _floats(v.lines_dist[sel], dd), _floats(v.lines_dir[sel], ad)
    lines = [[] for _ in observers]
    for i, j, d, a in zip(li, lj, l_dist, l_dir):
        lines[i].append(SeenMarker(name=LINE_NAMES[j], dist=d, dir=a))
    # players
    pi, pj, sel = pick(v.players_seen)
    cols = [_floats(v.players_dist[sel], dd), _floats(v.players_dir[sel], ad),
            _floats(v.players_dist_chg[sel], cd), _floats(v.players_dir_chg[sel], xd),
            _floats(v.players_body_dir[sel], ad), _floats(v.players_head_dir[sel], ad),
            v.players_in_cone[sel].tolist(), v.players_team_known[sel].tolist(),
            v.players_unum_known[sel].tolist()]
    seen = [[] for _ in observers]
    for i, j, d, a, dc, ac, bd, hd, cone, team, unum in zip(pi, pj, *cols):
        if unum:
            sp = SeenPlayer(dist=d, dir=a, side=SIDE_NAMES[side_names[j]], unum=unums[j], distchg=dc, dirchg=ac,
                            body_dir=bd, head_dir=hd, in_cone=cone)
        else:
            sp = SeenPlayer(dist=d, dir=a, side=SIDE_NAMES[side_names[j]] if team else None, unum=None,
                            distchg=None, dirchg=None, body_dir=None, head_dir=None, in_cone=cone)
        seen[i].append(sp)
    # ball
    bsel = (r, o)
    bcols = [v.ball_seen[bsel].tolist(), v.ball_in_cone[bsel].tolist(), v.ball_has_chg[bsel].tolist(),
             _floats(v.ball_dist[bsel], dd), _floats(v.ball_dir[bsel], ad),
             _floats(v.ball_dist_chg[bsel], cd), _floats(v.ball_dir_chg[bsel], xd)]
    result = {}
    for i, (key, bseen, cone, chg, d, a, dc, ac) in enumerate(zip(observers, *bcols)):
        ball = None
        if bseen:
            ball = SeenBall(dist=d, dir=a, distchg=dc if chg else None, dirchg=ac if chg else None, in_cone=cone)
        result[key] = Visual(ball=ball, players=tuple(seen[i]), flags=tuple(flags[i]), lines=tuple(lines[i]))
    return result
