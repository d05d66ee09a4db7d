"""A player's world model: where it is, where the ball is, where the others are, from its percepts alone.

Everything it exposes is in the TEAM frame: metres, origin at the centre spot, our team attacks +x, y to the
left of that direction, angles counter-clockwise in degrees in (-180, 180]. For side 'left' that is the
global frame of il_msgs_py; for side 'right' global (x, y) is team (-x, -y) and a global angle a is team angle
a + 180. Skills so never care which side they play on. `to_team` / `to_global` convert.

Once per cycle `update(percept, last_command)` is called with that cycle's percept and the command the player
sent in the previous cycle (the one the simulator carried out in the step that led to this percept):

- Self: the last command is replayed (turn: body += moment / (1 + inertia_moment |v|); dash: accel = effort
  power dir_rate dash_power_rate along body + d; move: placed) and checked against the body sense's counts
  (a command that was not carried out is not replayed). The neck is tracked from turn_neck and checked
  against head_angle. The displacement of the cycle is the body sense's velocity / player_decay (what the
  server moved the player by), unless the velocity shows a collision (then the dash model's). When a visual
  arrives the face direction and position are measured from the flags (a weighted 2-D rigid fit: the
  rotation and translation that best map the flags' local vectors onto their field positions, weights
  1 / expected squared error, so near flags count most) and from the boundary lines (a line's dir gives the
  face exactly to its rounding, its distance one coordinate), then fused with the dead-reckoned pose by their
  variances.
- Ball: a Kalman filter on (x, y, vx, vy) with the server's motion model (pos += v, v *= ball_decay), a
  replay of our own kicks (the spec's kick equation), position measurements with the quantisation's
  radial / tangential errors and, when distchg / dirchg are given, velocity measurements from them
  (v = v_self + distchg e + rad(dirchg) dist e_perp, the inverse of the server's calcVel); without them the
  filter differences successive sightings. A sighting the prediction cannot explain (a kick by someone else,
  a collision, a referee's placement) resets the filter to it.
- Players: tracks with identity (team, number) when the sighting has it; sightings without are matched to
  the nearest compatible track within a gate that grows with the time since it was seen, else they start
  an anonymous track. Tracks are carried forward (players with a seen velocity pos += v, v *= player_decay;
  anonymous players keep still) with conf = decay ** (cycles since seen), and dropped below conf_floor, or
  when a visual should have shown them (well inside the view cone, or well within visible_distance, where
  the ball and players are sensed in every direction) and did not.

Only numpy, the standard library and il_msgs_py: it runs inside player nodes and in training.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np

from il_msgs_py.contract import SIDES
from il_msgs_py.messages import Command, Dash, Heard, Kick, Move, Percept, SeenBall, Turn, Visual
from il_msgs_py.server_params import ServerParams

__all__ = ['WorldModel', 'SelfState', 'BallState', 'TrackedPlayer', 'normalize_angle']

_DEG = math.pi / 180.0
_RAD = 180.0 / math.pi
_BIG = 1e6          # variance of what is not known at all (m^2, deg^2)
_UNIFORM = 1.0 / 12.0   # variance of a rounding error, per squared step
# The longest gap between two percepts predicted step by step. By then every velocity has decayed to nothing
# (the ball's by 0.94^300 < 1e-8) and every estimate is as uncertain as it gets, so a longer gap (a simulator
# restarted from a checkpoint, or a percept with a forged cycle) is predicted as this one instead of costing a
# loop over all its cycles.
MAX_GAP_CYCLES = 300


def normalize_angle(a: float) -> float:
    """Degrees into (-180, 180]."""
    a = math.fmod(a, 360.0)
    if a > 180.0:
        a -= 360.0
    elif a <= -180.0:
        a += 360.0
    return a


# ---------------------------------------------------------------------------------------------------------
# what the model exposes (snapshots; team frame)

@dataclass(frozen=True)
class SelfState:
    """The player itself, team frame. body / face (= body + neck) in degrees, neck relative to the body;
    (vx, vy) in m/cycle after this cycle's decay (what the next cycle starts from). conf = decay ** (cycles
    since the last visual that fixed the position to within WorldModel.FIX_STD), 0 before one; pos_std /
    dir_std: the model's own estimate of its position (m) and body direction (degrees) error."""

    x: float
    y: float
    vx: float
    vy: float
    body: float
    face: float
    neck: float
    stamina: float
    effort: float
    conf: float
    pos_std: float
    dir_std: float


@dataclass(frozen=True)
class BallState:
    """The ball, team frame, velocity in m/cycle. conf = decay ** (cycles since seen); 0 when a visual that
    should have shown it (the model's ball well inside the view cone or well within visible_distance) did not."""

    x: float
    y: float
    vx: float
    vy: float
    last_seen: int
    conf: float
    pos_std: float


@dataclass(frozen=True)
class TrackedPlayer:
    """Another player, team frame. side: 'us', 'them', or None (too far to tell the team); unum None: never
    seen close enough to read it. body: its body direction when last seen with identity, else None."""

    side: str | None
    unum: int | None
    x: float
    y: float
    vx: float
    vy: float
    last_seen: int
    conf: float
    body: float | None = None
    pos_std: float = 0.0


class _Track:
    __slots__ = ('side', 'unum', 'x', 'y', 'vx', 'vy', 'var', 'last_seen', 'body', 'seen_now')

    def __init__(self, side, unum, x, y, vx, vy, var, last_seen, body):
        self.side, self.unum, self.x, self.y, self.vx, self.vy = side, unum, x, y, vx, vy
        self.var, self.last_seen, self.body, self.seen_now = var, last_seen, body, True


_CENTRE_MODES = frozenset(('before_kick_off', 'kick_off_l', 'kick_off_r', 'goal_l', 'goal_r'))


# ---------------------------------------------------------------------------------------------------------

class WorldModel:
    """One player's belief about the world, in its team frame (see the module docstring).

    decay: per-cycle confidence decay of things not seen (the paper's temporal decay); tracks whose
    confidence falls below conf_floor are dropped (`last_opponent` is kept regardless)."""

    PLAYER_PROCESS_VAR = 0.3 ** 2   # m^2 per cycle: how far an unseen player's unknown dashes take it
    MAX_GATE = 20.0                 # m: the most a gate grows by with the time since a track was seen
    FIX_STD = 1.0                   # m: a visual that leaves the position this sure is a fix (SelfState.conf)

    def __init__(self, side: str, unum: int, params: ServerParams = ServerParams(), decay: float = 0.95,
                 conf_floor: float = 0.05):
        if side not in SIDES:
            raise ValueError(f'side must be one of {SIDES}, got {side!r}')
        self.side, self.unum, self.params = side, unum, params
        self.decay, self.conf_floor = decay, conf_floor
        self._s = 1.0 if side == 'left' else -1.0
        self._rot = 0.0 if side == 'left' else 180.0
        s, p = self._s, params
        self._flags = {n: (s * x, s * y) for n, (x, y) in p.field.flags().items()}
        hx, hy = p.field.pitch_length / 2, p.field.pitch_width / 2
        # line -> (axis 0: x / 1: y, the line's team coordinate, team-frame normal towards it from inside)
        self._lines = {name: (axis, s * c, normalize_angle(n + self._rot)) for name, (axis, c, n) in
                       {'l l': (0, -hx, 180.0), 'l r': (0, hx, 0.0), 'l t': (1, hy, 90.0),
                        'l b': (1, -hy, -90.0)}.items()}
        # sensing error model: variances of quantised distances (relative and absolute parts) and directions
        self._dir_var = (p.dir_quantize * _DEG) ** 2 * _UNIFORM                 # rad^2
        self._land_rel = p.quantize_step_l ** 2 * _UNIFORM
        self._obj_rel = p.quantize_step ** 2 * _UNIFORM
        self._dist_abs = p.dist_quantize ** 2 * _UNIFORM
        self._flag_rel = 0.5 * (self._land_rel + self._dir_var)                 # isotropic, per axis
        self._chg_r = p.dist_chg_quantize ** 2 * _UNIFORM                       # (m/cycle / m)^2
        self._chg_t = (p.dir_chg_quantize * _DEG) ** 2 * _UNIFORM
        self._speed_var = p.body_speed_quantize ** 2 * _UNIFORM
        # state: self
        self.cycle = -1
        self.play_mode = 'before_kick_off'
        self.heard: tuple[Heard, ...] = ()
        self._x = self._y = 0.0
        self._pos_var = _BIG
        self._vx = self._vy = 0.0
        self._body, self._body_var, self._neck = 0.0, _BIG, 0.0
        self._stamina, self._effort = p.stamina_max, 1.0
        self._view_width = 'normal'
        self._last_fix: int | None = None
        self._counts: dict[str, int] | None = None
        # ball: Kalman state and covariance, team frame
        self._bx: np.ndarray | None = None
        self._bP: np.ndarray | None = None
        self._ball_seen: int | None = None
        self._ball_lost = False
        # players
        self._tracks: list[_Track] = []
        self._last_opp: _Track | None = None
        self._cache: dict[str, object] = {}

    # what __init__ derives from the parameters and nothing changes afterwards: copies share it
    _SHARED = frozenset(('params', '_flags', '_lines'))

    def __deepcopy__(self, memo) -> WorldModel:
        """A copy whose state goes its own way (a trainer forks a world, models and all). The parameters and
        the flag and line tables are shared, not copied: copying them was two thirds of a fork's cost."""
        twin = object.__new__(type(self))
        memo[id(self)] = twin
        for k, v in self.__dict__.items():
            twin.__dict__[k] = v if k in self._SHARED else copy.deepcopy(v, memo)
        return twin

    # -- frames ---------------------------------------------------------------------------------------------
    def to_team(self, x: float, y: float) -> tuple[float, float]:
        """Global (il_msgs_py) coordinates -> this team's frame."""
        return self._s * x, self._s * y

    def to_global(self, x: float, y: float) -> tuple[float, float]:
        """This team's frame -> global coordinates (the same mirror)."""
        return self._s * x, self._s * y

    def to_team_dir(self, a: float) -> float:
        """A global direction (degrees) -> this team's frame."""
        return normalize_angle(a + self._rot)

    def to_global_dir(self, a: float) -> float:
        return normalize_angle(a - self._rot)

    # -- the one entry point ----------------------------------------------------------------------------------
    def update(self, percept: Percept, last_command: Command | None = None) -> None:
        """Take in this cycle's percept; last_command: what the player sent in the previous cycle."""
        bs = percept.body
        dt = 1 if self.cycle < 0 else min(max(0, percept.cycle - self.cycle), MAX_GAP_CYCLES)
        if 0 <= percept.cycle < self.cycle:
            self._rewind(self.cycle - percept.cycle)
        if self._counts is None:
            done = None                 # first percept: believe the command was carried out
        else:
            done = {k: bs.counts.get(k, 0) > v for k, v in self._counts.items()}
        body_cmd = last_command.body if last_command is not None else None

        def carried_out(kind: str) -> bool:
            return done is None or done.get(kind, False)

        kick_acc = None
        if isinstance(body_cmd, Kick) and carried_out('kick') and self._bx is not None:
            kick_acc = self._kick_accel(body_cmd)
        if dt > 0:
            self._predict_self(last_command, body_cmd, carried_out, bs, dt)
            self._predict_ball(dt, kick_acc)
            self._predict_tracks(dt)
        else:
            self._neck_and_velocity(bs)
        self.cycle = percept.cycle
        self._counts = dict(bs.counts)
        self._stamina, self._effort, self._view_width = bs.stamina, bs.effort, bs.view_width
        changed = percept.play_mode != self.play_mode
        self.play_mode = percept.play_mode
        self.heard = percept.hear
        self._referee_ball(changed)
        for t in self._tracks:
            t.seen_now = False
        see = percept.see
        if see is not None:
            self._localise(see)
            self._see_ball(see.ball)
            self._see_players(see)
        self._forget(see)
        self._cache = {}

    def _rewind(self, by: int) -> None:
        """The clock went back (a simulator restarted from an earlier checkpoint, or a percept with a forged
        cycle before): move every stamp back with it, so that ages stay what they were instead of turning
        negative (a confidence decay ** -age above 1, or beyond a float's range)."""
        if self._last_fix is not None:
            self._last_fix -= by
        if self._ball_seen is not None:
            self._ball_seen -= by
        for t in self._tracks:
            t.last_seen -= by

    # -- self ---------------------------------------------------------------------------------------------------
    def _neck_and_velocity(self, bs) -> None:
        if abs(self._neck - bs.head_angle) > 0.5 + 1e-6:
            self._neck = bs.head_angle
        a = (self._body + self._neck + bs.speed_dir) * _DEG
        self._vx, self._vy = bs.speed * math.cos(a), bs.speed * math.sin(a)

    def _predict_self(self, cmd, body_cmd, carried_out, bs, dt: int) -> None:
        p = self.params
        speed_prev = math.hypot(self._vx, self._vy)
        ax = ay = 0.0
        moved = None
        if isinstance(body_cmd, Turn) and carried_out('turn'):
            moment = min(max(body_cmd.moment, p.minmoment), p.maxmoment)
            delta = moment / (1.0 + p.inertia_moment * speed_prev)
            self._body = normalize_angle(self._body + delta)
            self._body_var += (p.player_rand * delta) ** 2 / 3.0
        elif isinstance(body_cmd, Dash) and carried_out('dash'):
            power = min(max(body_cmd.power, p.min_dash_power), p.max_dash_power, self._stamina)
            d = float(round(min(max(body_cmd.direction, p.minmoment), p.maxmoment)))  # half to even, as rint
            a = self._effort * power * _dash_rate(d, p) * p.dash_power_rate
            ang = (self._body + d) * _DEG
            ax, ay = a * math.cos(ang), a * math.sin(ang)
            n = math.hypot(ax, ay)
            if n > p.player_accel_max:
                ax, ay = ax * p.player_accel_max / n, ay * p.player_accel_max / n
        elif isinstance(body_cmd, Move) and carried_out('move'):
            hx = p.field.pitch_length / 2 + p.field.pitch_margin
            hy = p.field.pitch_width / 2 + p.field.pitch_margin
            moved = (min(max(body_cmd.x, -hx), hx), min(max(body_cmd.y, -hy), hy))
        self._body_var += 0.05 * dt      # unmodelled: deg^2 per cycle
        if cmd is not None and cmd.turn_neck is not None and carried_out('turn_neck'):
            moment = min(max(cmd.turn_neck, p.minneckmoment), p.maxneckmoment)
            self._neck = min(max(self._neck + moment, p.minneckang), p.maxneckang)
        # predicted motion of the (first) cycle
        vx, vy = self._vx + ax, self._vy + ay
        n = math.hypot(vx, vy)
        if n > p.player_speed_max:
            vx, vy = vx * p.player_speed_max / n, vy * p.player_speed_max / n
        pred_vx, pred_vy = vx * p.player_decay, vy * p.player_decay
        self._neck_and_velocity(bs)     # measured velocity (after this cycle's decay), with the new face
        if moved is not None:
            self._x, self._y = moved
            self._pos_var = 1e-4
            return
        sx, sy = self._vx, self._vy
        pred2 = pred_vx * pred_vx + pred_vy * pred_vy
        collided = pred2 > 0.05 ** 2 and sx * pred_vx + sy * pred_vy < 0.3 * pred2
        face_var = self._body_var * _DEG * _DEG
        if dt == 1 and not collided:
            dx, dy = sx / p.player_decay, sy / p.player_decay
            step2 = dx * dx + dy * dy
            self._pos_var += self._speed_var / p.player_decay ** 2 + step2 * (self._dir_var + face_var) + 1e-4
        else:
            # a collision (the sensed velocity was reversed, the player pushed apart), or cycles missed
            dx, dy = vx, vy
            k = p.player_decay
            for _ in range(dt - 1):
                vx, vy = vx * k, vy * k
                dx, dy = dx + vx, dy + vy
            step2 = dx * dx + dy * dy
            self._pos_var += (p.player_rand ** 2 + face_var) * step2 + (p.player_size ** 2 if collided else 0.0) \
                + 0.05 * (dt - 1)
        self._x += dx
        self._y += dy

    def _localise(self, see: Visual) -> None:
        """Face direction and position from the flags and lines of a visual, fused with the prediction."""
        # flags: weighted sums for the rigid fit (local face-frame vectors l onto team-frame positions f)
        W = slx = sly = sfx = sfy = scr = sdt = sll = 0.0
        n = 0
        flags = self._flags
        rel, ab = self._flag_rel, 0.5 * self._dist_abs
        for m in see.flags:
            f = flags.get(m.name)
            if f is None:
                continue
            d = m.dist
            a = m.dir * _DEG
            lx, ly = d * math.cos(a), d * math.sin(a)
            fx, fy = f
            w = 1.0 / (rel * d * d + ab)
            W += w
            slx += w * lx
            sly += w * ly
            sfx += w * fx
            sfy += w * fy
            scr += w * (lx * fy - ly * fx)
            sdt += w * (lx * fx + ly * fy)
            sll += w * (lx * lx + ly * ly)
            n += 1
        faces = []      # (face degrees, variance deg^2) measured by this visual
        if n >= 2:
            lcx, lcy, fcx, fcy = slx / W, sly / W, sfx / W, sfy / W
            cross = scr - W * (lcx * fcy - lcy * fcx)
            dot = sdt - W * (lcx * fcx + lcy * fcy)
            spread = sll - W * (lcx * lcx + lcy * lcy)
            if spread > 0.0:
                var = _RAD * _RAD / spread
                if var < 30.0 ** 2:
                    faces.append((math.atan2(cross, dot) * _RAD, var))
        # lines: the face to the rounding of dir, and one coordinate
        prior_face = self._body + self._neck
        line_fixes = []
        if see.lines:
            ref = faces[0][0] if faces else (prior_face if self._body_var < 45.0 ** 2 else None)
            for m in see.lines:
                spec = self._lines.get(m.name)
                if spec is None:
                    continue
                axis, coord, normal = spec
                face = normalize_angle(normal - m.dir)
                if ref is not None and abs(normalize_angle(face - ref)) > 90.0:
                    normal = normalize_angle(normal + 180.0)     # we stand beyond the line
                    face = normalize_angle(face + 180.0)
                faces.append((face, self._dir_var * _RAD * _RAD))
                s = m.dir * _DEG
                perp = m.dist * math.cos(s)
                u = math.cos(normal * _DEG) if axis == 0 else math.sin(normal * _DEG)
                var = self._land_rel * m.dist ** 2 + self._dist_abs + (m.dist * math.sin(s)) ** 2 * self._dir_var
                line_fixes.append((axis, coord - perp * u, var))
        # face: the visual's measurements, then the prediction if it agrees
        face_var = self._body_var
        face = prior_face
        if faces:
            ref = faces[0][0]
            sw = swa = 0.0
            for a, v in faces:
                sw += 1.0 / v
                swa += normalize_angle(a - ref) / v
            vis_face, vis_var = normalize_angle(ref + swa / sw), 1.0 / sw
            diff = normalize_angle(prior_face - vis_face)
            if diff * diff <= 16.0 * (vis_var + self._body_var) + 1.0:
                k = vis_var / (vis_var + self._body_var)
                face, face_var = normalize_angle(vis_face + k * diff), (1.0 - k) * vis_var
            else:
                face, face_var = vis_face, vis_var
        self._body = normalize_angle(face - self._neck)
        self._body_var = face_var
        if n == 0 and not line_fixes:
            return
        # position: information-form fusion of the flags' fit, the lines and the prediction (2 x 2)
        i11 = i12 = i22 = b1 = b2 = 0.0
        if n >= 1:
            c, s = math.cos(face * _DEG), math.sin(face * _DEG)
            lcx, lcy = slx / W, sly / W
            rx, ry = c * lcx - s * lcy, s * lcx + c * lcy
            zx, zy = sfx / W - rx, sfy / W - ry
            # covariance: 1/W per axis plus the face error swinging the mean local vector (r) sideways
            fv = face_var * _DEG * _DEG
            c11, c12, c22 = 1.0 / W + fv * ry * ry, -fv * rx * ry, 1.0 / W + fv * rx * rx
            det = c11 * c22 - c12 * c12
            i11, i12, i22 = c22 / det, -c12 / det, c11 / det
            b1, b2 = i11 * zx + i12 * zy, i12 * zx + i22 * zy
        for axis, z, v in line_fixes:
            if axis == 0:
                i11 += 1.0 / v
                b1 += z / v
            else:
                i22 += 1.0 / v
                b2 += z / v
        # the prediction, unless the visual contradicts it (moved by the referee, a collision...)
        pv = self._pos_var
        det = i11 * i22 - i12 * i12
        if det > 1e-12:
            vx_ = (i22 * b1 - i12 * b2) / det
            vy_ = (i11 * b2 - i12 * b1) / det
            ex, ey = self._x - vx_, self._y - vy_
            trace_cov = (i11 + i22) / det
            if ex * ex + ey * ey > 25.0 * (pv + 0.5 * trace_cov) + 1.0:
                pv = _BIG
        i11 += 1.0 / pv
        i22 += 1.0 / pv
        b1 += self._x / pv
        b2 += self._y / pv
        det = i11 * i22 - i12 * i12
        self._x = (i22 * b1 - i12 * b2) / det
        self._y = (i11 * b2 - i12 * b1) / det
        self._pos_var = 0.5 * (i11 + i22) / det
        if self._pos_var < self.FIX_STD ** 2:
            self._last_fix = self.cycle

    # -- ball -----------------------------------------------------------------------------------------------
    def _kick_accel(self, kick: Kick) -> tuple[float, float, float]:
        """The acceleration (and its noise variance per axis) our kick of the previous cycle gave the ball,
        from the model's ball and pose before this cycle's motion (as the server computes it)."""
        p = self.params
        bx, by, bvx, bvy = self._bx
        rx, ry = bx - self._x, by - self._y
        centre = math.hypot(rx, ry)
        power = min(max(kick.power, p.minpower), p.maxpower)
        kdir = min(max(kick.direction, p.minmoment), p.maxmoment)
        dir_diff = abs(normalize_angle(math.atan2(ry, rx) * _RAD - self._body))
        dist = max(centre - p.player_size - p.ball_size, 0.0)
        ep = power * p.kick_power_rate * (1.0 - 0.25 * dir_diff / 180.0 - 0.25 * dist / p.kickable_margin)
        a = (self._body + kdir) * _DEG
        speed_rate = 0.5 + 0.5 * math.hypot(bvx, bvy) / (p.ball_speed_max * p.ball_decay)
        pos_rate = 0.5 + 0.25 * (dir_diff / 180.0 + dist / p.kickable_margin)
        max_rand = p.kick_rand * abs(power) / p.maxpower * (pos_rate + speed_rate)
        # plus the model's own doubt about where the ball was relative to the body (ep depends on it)
        var = max_rand ** 2 / 6.0 + (0.1 * ep) ** 2
        return ep * math.cos(a), ep * math.sin(a), var

    def _predict_ball(self, dt: int, kick_acc) -> None:
        if self._bx is None:
            return
        p = self.params
        X, P = self._bx, self._bP
        k = p.ball_decay
        for i in range(dt):
            extra = 0.0
            if i == 0 and kick_acc is not None:
                ax, ay, extra = kick_acc
                n = math.hypot(ax, ay)
                if n > p.ball_accel_max:
                    ax, ay = ax * p.ball_accel_max / n, ay * p.ball_accel_max / n
                vx, vy = X[2] + ax, X[3] + ay
                n = math.hypot(vx, vy)
                if n > p.ball_speed_max:
                    vx, vy = vx * p.ball_speed_max / n, vy * p.ball_speed_max / n
                X = np.array([X[0], X[1], vx, vy])
            speed = math.hypot(X[2], X[3])
            q = (p.ball_rand * speed) ** 2 / 6.0 + extra + 1e-4
            X = np.array([X[0] + X[2], X[1] + X[3], X[2] * k, X[3] * k])
            F = _F_ball(k)
            P = F @ P @ F.T + _Q_ball(q, k)     # the kick's noise entered the velocity before it moved
        self._bx, self._bP = X, P

    def _referee_ball(self, changed: bool) -> None:
        """What the rules tell: outside play_on the ball stands still; entering a kick-off, before_kick_off or
        a goal mode it is on the centre spot (a sighting that says otherwise wins afterwards)."""
        if self.play_mode == 'play_on':
            return
        if self.play_mode in _CENTRE_MODES and (changed or self._bx is None):
            self._bx = np.zeros(4)
            self._bP = np.diag([1e-4, 1e-4, 1e-6, 1e-6])
            self._ball_seen, self._ball_lost = self.cycle, False
        elif self._bx is not None:
            X, P = self._bx.copy(), self._bP.copy()
            X[2:] = 0.0
            P[2:, :] = 0.0
            P[:, 2:] = 0.0
            P[2, 2] = P[3, 3] = 1e-6
            if changed:     # the ball was placed for the set play: trust the next sighting
                P[0, 0] += 4.0
                P[1, 1] += 4.0
            self._bx, self._bP = X, P

    def _see_ball(self, sb: SeenBall | None) -> None:
        if sb is None:
            return
        face = (self._body + self._neck) * _DEG
        a = face + sb.dir * _DEG
        ex, ey = math.cos(a), math.sin(a)
        d = max(sb.dist, 1e-3)
        mx, my = self._x + d * ex, self._y + d * ey
        face_var = self._body_var * _DEG * _DEG
        var_r = self._obj_rel * d * d + self._dist_abs
        var_t = (self._dir_var + face_var) * d * d
        # position covariance: radial / tangential, plus our own position's
        Rp = _rt_cov(ex, ey, var_r, var_t, self._pos_var)
        play_on = self.play_mode == 'play_on'
        if sb.distchg is not None and sb.dirchg is not None and play_on:
            vt = sb.dirchg * _DEG * d
            vr = sb.distchg
            mvx = self._vx + vr * ex - vt * ey
            mvy = self._vy + vr * ey + vt * ex
            self_v = self._speed_var + (self._vx ** 2 + self._vy ** 2) * (self._dir_var + face_var)
            wr = self._chg_r * d * d + self._obj_rel * vr * vr
            wt = self._chg_t * d * d + self._obj_rel * vt * vt + face_var * (vr * vr)
            Rv = _rt_cov(ex, ey, wr, wt, self_v)
            z = np.array([mx, my, mvx, mvy])
            R = np.zeros((4, 4))
            R[:2, :2], R[2:, 2:] = Rp, Rv
            H = None
        else:
            z, R, H = np.array([mx, my]), Rp, _H_POS
        if self._bx is None or self._ball_lost_for_good():
            X = np.zeros(4)
            P = np.diag([_BIG, _BIG, 1.5 ** 2, 1.5 ** 2]) if play_on else np.diag([_BIG, _BIG, 1e-6, 1e-6])
            self._bx, self._bP = X, P
        X, P, ok = _kalman(self._bx, self._bP, z, R, H, gate=25.0 if H is None else 16.0)
        if not ok:      # kicked, collided or placed: start again from this sighting
            P0 = np.diag([_BIG, _BIG, 1.5 ** 2, 1.5 ** 2]) if play_on else np.diag([_BIG, _BIG, 1e-6, 1e-6])
            X0 = np.array([mx, my, 0.0, 0.0])
            X, P, _ = _kalman(X0, P0, z, R, H, gate=None)
        if not play_on:
            X[2:] = 0.0
        self._bx, self._bP = X, P
        self._ball_seen, self._ball_lost = self.cycle, False

    def _ball_lost_for_good(self) -> bool:
        return self._ball_seen is not None and (self.decay ** (self.cycle - self._ball_seen) < self.conf_floor
                                                or self._ball_lost)

    # -- players ----------------------------------------------------------------------------------------------
    def _predict_tracks(self, dt: int) -> None:
        k = self.params.player_decay
        q = self.PLAYER_PROCESS_VAR * dt
        for t in self._tracks:
            if t.vx or t.vy:
                f = (1.0 - k ** dt) / (1.0 - k)
                t.x += t.vx * f
                t.y += t.vy * f
                t.vx *= k ** dt
                t.vy *= k ** dt
            t.var += q

    def _see_players(self, see: Visual) -> None:
        if not see.players:
            return
        face = self._body + self._neck
        face_var = self._body_var * _DEG * _DEG
        mine = self.side
        cyc = self.cycle
        ident = {(t.side, t.unum): t for t in self._tracks if t.unum is not None}
        anonymous = []
        for sp in see.players:
            team = None if sp.side is None else ('us' if sp.side == mine else 'them')
            a = (face + sp.dir) * _DEG
            ex, ey = math.cos(a), math.sin(a)
            d = sp.dist
            mx, my = self._x + d * ex, self._y + d * ey
            var = 0.5 * (self._obj_rel * d * d + self._dist_abs + (self._dir_var + face_var) * d * d) + self._pos_var
            if sp.unum is None or team is None:
                anonymous.append((team, mx, my, var, d))
                continue
            vx = vy = 0.0
            if sp.distchg is not None and sp.dirchg is not None:
                vt = sp.dirchg * _DEG * d
                vx = self._vx + sp.distchg * ex - vt * ey
                vy = self._vy + sp.distchg * ey + vt * ex
            body = normalize_angle(face + sp.body_dir) if sp.body_dir is not None else None
            t = ident.get((team, sp.unum))
            if t is None:
                # first seen with its number: it may be an anonymous track already
                t = self._nearest(mx, my, var, lambda tr: tr.unum is None and tr.side in (team, None))
                if t is not None:
                    t.side, t.unum = team, sp.unum
                else:
                    t = _Track(team, sp.unum, mx, my, vx, vy, var, cyc, body)
                    self._tracks.append(t)
                    ident[(team, sp.unum)] = t
                    continue
                ident[(team, sp.unum)] = t
            _fuse_track(t, mx, my, var)
            t.vx, t.vy, t.body, t.last_seen, t.seen_now = vx, vy, body, cyc, True
        if anonymous:
            self._match_anonymous(anonymous)
        seen_opps = [t for t in self._tracks if t.seen_now and t.side == 'them']
        if seen_opps:
            self._last_opp = min(seen_opps, key=lambda t: (t.x - self._x) ** 2 + (t.y - self._y) ** 2)

    def _gate(self, t: _Track, var: float) -> float:
        """How far a sighting may lie from a track to be that player: 1 m + 3 sigma of the sighting + the
        distance a player can run since the track was last seen (at most MAX_GATE)."""
        age = self.cycle - t.last_seen
        return 1.0 + 3.0 * math.sqrt(var) + min(self.params.player_speed_max * age, self.MAX_GATE)

    def _nearest(self, x: float, y: float, var: float, ok) -> _Track | None:
        """The compatible track nearest (x, y) within its gate."""
        best, best_d = None, math.inf
        for t in self._tracks:
            if not ok(t):
                continue
            d = math.hypot(t.x - x, t.y - y)
            if d <= self._gate(t, var) and d < best_d:
                best, best_d = t, d
        return best

    def _match_anonymous(self, anonymous) -> None:
        """Sightings without a number (or team): greedy global nearest-neighbour assignment to the tracks not
        seen in this visual (a sighting of unknown team fits any track, one of known team that team's
        tracks and those of unknown team); the rest start anonymous tracks (which keep still)."""
        cyc = self.cycle
        free = [t for t in self._tracks if not t.seen_now]
        pairs = []
        for i, (team, mx, my, var, _) in enumerate(anonymous):
            for j, t in enumerate(free):
                if team is not None and t.side is not None and t.side != team:
                    continue
                d = math.hypot(t.x - mx, t.y - my)
                if d <= self._gate(t, var):
                    pairs.append((d, i, j))
        pairs.sort()
        done_s, done_t = set(), set()
        for _, i, j in pairs:
            if i in done_s or j in done_t:
                continue
            done_s.add(i)
            done_t.add(j)
            team, mx, my, var, _ = anonymous[i]
            t = free[j]
            _fuse_track(t, mx, my, var)
            if t.side is None:
                t.side = team
            t.last_seen, t.seen_now = cyc, True
        for i, (team, mx, my, var, _) in enumerate(anonymous):
            if i not in done_s:
                self._tracks.append(_Track(team, None, mx, my, 0.0, 0.0, var, cyc, None))

    def _forget(self, see: Visual | None) -> None:
        """Drop tracks below the confidence floor, and those a visual should have shown but did not; mark
        the ball lost in that case."""
        cyc, decay, floor = self.cycle, self.decay, self.conf_floor
        check = see is not None and self._last_fix is not None
        if check:
            half = 0.5 * self.params.view_width({'narrow': 0, 'normal': 1, 'wide': 2}[self._view_width])
            face = self._body + self._neck
            near = self.params.visible_distance
            sd_self = math.sqrt(self._pos_var)

            def in_view(x, y, var):
                dx, dy = x - self._x, y - self._y
                d = math.hypot(dx, dy)
                slack = 2.0 * (math.sqrt(var) + sd_self)
                if d + slack < near:     # the ball and players this near are sensed all round, cone or not
                    return True
                margin = 3.0 + math.sqrt(self._body_var) + _RAD * math.atan2(slack, d)
                return abs(normalize_angle(math.atan2(dy, dx) * _RAD - face)) < half - margin
        keep = []
        for t in self._tracks:
            if decay ** (cyc - t.last_seen) < floor:
                continue
            if check and not t.seen_now and in_view(t.x, t.y, t.var):
                continue
            keep.append(t)
        self._tracks = keep
        if check and self._bx is not None and self._ball_seen != cyc and not self._ball_lost:
            P = self._bP
            if in_view(self._bx[0], self._bx[1], 0.5 * (P[0, 0] + P[1, 1])):
                self._ball_lost = True

    # -- what skills read ---------------------------------------------------------------------------------------
    @property
    def me(self) -> SelfState:
        s = self._cache.get('me')
        if s is None:
            conf = 0.0 if self._last_fix is None else self.decay ** (self.cycle - self._last_fix)
            s = self._cache['me'] = SelfState(
                x=self._x, y=self._y, vx=self._vx, vy=self._vy, body=self._body,
                face=normalize_angle(self._body + self._neck), neck=self._neck, stamina=self._stamina,
                effort=self._effort, conf=conf, pos_std=math.sqrt(self._pos_var),
                dir_std=math.sqrt(self._body_var))
        return s

    @property
    def ball(self) -> BallState | None:
        """None before the ball was first seen (or placed by the rules)."""
        if self._bx is None:
            return None
        s = self._cache.get('ball')
        if s is None:
            X, P = self._bx, self._bP
            conf = 0.0 if self._ball_lost else self.decay ** (self.cycle - self._ball_seen)
            s = self._cache['ball'] = BallState(
                x=float(X[0]), y=float(X[1]), vx=float(X[2]), vy=float(X[3]), last_seen=self._ball_seen,
                conf=conf, pos_std=math.sqrt(max(0.0, 0.5 * (P[0, 0] + P[1, 1]))))
        return s

    @property
    def cycles_since_ball_seen(self) -> int | None:
        """None before the ball was first seen."""
        return None if self._ball_seen is None else self.cycle - self._ball_seen

    def _snapshot(self, t: _Track) -> TrackedPlayer:
        return TrackedPlayer(side=t.side, unum=t.unum, x=t.x, y=t.y, vx=t.vx, vy=t.vy, last_seen=t.last_seen,
                             conf=self.decay ** (self.cycle - t.last_seen), body=t.body, pos_std=math.sqrt(t.var))

    @property
    def players(self) -> list[TrackedPlayer]:
        """Every tracked player, teammates, opponents and those whose team is unknown."""
        s = self._cache.get('players')
        if s is None:
            s = self._cache['players'] = [self._snapshot(t) for t in self._tracks]
        return s

    @property
    def teammates(self) -> list[TrackedPlayer]:
        return [t for t in self.players if t.side == 'us']

    @property
    def opponents(self) -> list[TrackedPlayer]:
        return [t for t in self.players if t.side == 'them']

    @property
    def last_opponent(self) -> TrackedPlayer | None:
        """The nearest opponent of the latest visual that showed any: its track while it is tracked, else
        where it was last believed to be (conf keeps decaying)."""
        return None if self._last_opp is None else self._snapshot(self._last_opp)

    @property
    def opponent_goal(self) -> tuple[float, float]:
        return self.params.field.pitch_length / 2, 0.0

    @property
    def own_goal(self) -> tuple[float, float]:
        return -self.params.field.pitch_length / 2, 0.0

    def relative(self, x: float, y: float) -> tuple[float, float]:
        """(distance, direction relative to the BODY, degrees) of a team-frame point."""
        dx, dy = x - self._x, y - self._y
        return math.hypot(dx, dy), normalize_angle(math.atan2(dy, dx) * _RAD - self._body)

    def ball_relative(self) -> tuple[float, float] | None:
        """(distance, direction relative to the body) of the model's ball; None if there is none."""
        if self._bx is None:
            return None
        return self.relative(float(self._bx[0]), float(self._bx[1]))

    def kickable(self) -> bool:
        """The model's ball within params.kickable_distance of the model's self."""
        r = self.ball_relative()
        return r is not None and r[0] <= self.params.kickable_distance


# ---------------------------------------------------------------------------------------------------------
# helpers

def _dash_rate(d: float, p: ServerParams) -> float:
    a = abs(d)
    if a <= 90.0:
        return p.side_dash_rate + (1.0 - p.side_dash_rate) * (1.0 - a / 90.0)
    return p.back_dash_rate - (p.back_dash_rate - p.side_dash_rate) * (1.0 - (a - 90.0) / 90.0)


def _F_ball(k: float) -> np.ndarray:
    F = _F_CACHE.get(k)
    if F is None:
        F = _F_CACHE[k] = np.array([[1.0, 0, 1, 0], [0, 1, 0, 1], [0, 0, k, 0], [0, 0, 0, k]])
    return F


_F_CACHE: dict[float, np.ndarray] = {}
_H_POS = np.array([[1.0, 0, 0, 0], [0, 1, 0, 0]])


def _Q_ball(q: float, k: float) -> np.ndarray:
    """A velocity disturbance of variance q per axis that moves the ball this cycle and decays with it."""
    return q * np.array([[1.0, 0, k, 0], [0, 1, 0, k], [k, 0, k * k, 0], [0, k, 0, k * k]])


def _rt_cov(ex: float, ey: float, var_r: float, var_t: float, iso: float) -> np.ndarray:
    """2 x 2 covariance with var_r along (ex, ey), var_t across it, plus iso on both axes."""
    dr = var_r - var_t
    return np.array([[var_t + dr * ex * ex + iso, dr * ex * ey], [dr * ex * ey, var_t + dr * ey * ey + iso]])


def _fuse_track(t: _Track, x: float, y: float, var: float) -> None:
    """Isotropic fusion of a track's prediction with a sighting; a sighting far outside both errors wins."""
    dx, dy = x - t.x, y - t.y
    if dx * dx + dy * dy > 16.0 * (t.var + var) + 1.0:
        t.x, t.y, t.var = x, y, var
        return
    k = t.var / (t.var + var)
    t.x += k * dx
    t.y += k * dy
    t.var = (1.0 - k) * t.var


def _kalman(X, P, z, R, H, gate):
    """One Kalman update; H None: z measures the whole state. Returns (X, P, accepted): not accepted when the
    innovation's squared Mahalanobis distance exceeds gate (then X, P are returned unchanged)."""
    if H is None:
        y = z - X
        S = P + R
        PHt = P
    else:
        y = z - H @ X
        PHt = P @ H.T
        S = H @ PHt + R
    Sinv = np.linalg.inv(S)
    if gate is not None and float(y @ Sinv @ y) > gate:
        return X, P, False
    K = PHt @ Sinv
    X = X + K @ y
    if H is None:
        P = P - K @ P
    else:
        P = P - K @ H @ P
    P = 0.5 * (P + P.T)
    return X, P, True
