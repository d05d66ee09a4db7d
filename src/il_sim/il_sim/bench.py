"""Benchmark of the vectorised core against a naive per-world Python loop of the same physics.

`il bench sim` runs it: world-steps per second for 1 v 1 and 11 v 11 at several batch sizes, physics alone
and physics plus every player's percepts, each beside the naive loop measured in the same run.
"""
from __future__ import annotations

import math
import random
import time

import numpy as np

from il_msgs_py.field import FIELD

from .core.params import ServerParams
from .core.physics import DASH, KICK, TURN, Actions
from .core.sim import Simulator
from .core import vision

BATCHES = (1, 64, 1024, 4096)


def _actions(rng: np.random.Generator, batch: int, players: int) -> Actions:
    """A fixed mix of dashes, turns and kicks, the same every cycle."""
    a = Actions.idle(batch, players)
    a.kind[:] = rng.choice([DASH, DASH, TURN, KICK], size=(batch, players))
    a.arg1[:] = rng.uniform(20, 100, size=(batch, players))
    a.arg2[:] = rng.uniform(-60, 60, size=(batch, players))
    return a


def _setup(n: int, batch: int, seed: int) -> tuple[Simulator, Actions]:
    sim = Simulator(batch=batch, n_left=n, n_right=n, seed=seed)
    sim.set_play_mode('play_on')
    rng = np.random.default_rng(seed)
    sim.world.pos[:] = rng.uniform(-40, 40, sim.world.pos.shape)
    sim.world.ball_pos[:] = rng.uniform(-20, 20, sim.world.ball_pos.shape)
    return sim, _actions(rng, batch, 2 * n)


def vector_rate(n: int, batch: int, percepts: bool, seconds: float, seed: int = 0) -> float:
    """World-steps per second of the core."""
    sim, a = _setup(n, batch, seed)
    p = sim.params

    visual = vision.compute_visual(sim.world, p, sim.noise, sim.vision_rng, sim.due)

    def one():
        sim.step(a)
        if percepts:
            vision.compute_visual(sim.world, p, sim.noise, sim.vision_rng, sim.due, out=visual)
            vision.body_sense(sim.world, p)
    one()
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds or steps < 3:
        one()
        steps += 1
    return steps * batch / (time.perf_counter() - t0)


class NaiveWorld:
    """One world in plain Python objects, stepped with the same equations one player at a time: the
    baseline a per-world simulator (like a server per match) would give."""

    def __init__(self, n: int, rng: random.Random):
        self.p = ServerParams()
        self.rng = rng
        P = 2 * n
        self.pos = [[rng.uniform(-40, 40), rng.uniform(-40, 40)] for _ in range(P)]
        self.vel = [[0.0, 0.0] for _ in range(P)]
        self.body = [0.0] * P
        self.neck = [0.0] * P
        self.stamina = [self.p.stamina_max] * P
        self.effort = [1.0] * P
        self.recovery = [1.0] * P
        self.capacity = [self.p.stamina_capacity] * P
        self.ball = [rng.uniform(-20, 20), rng.uniform(-20, 20)]
        self.ball_vel = [0.0, 0.0]
        self.flags = list(FIELD.flags().values())
        self.phase = [0] * P

    def _noise(self, v, rand):
        r = self.rng.uniform(0, rand * math.hypot(*v))
        a = math.radians(self.rng.uniform(-180, 180))
        return [v[0] + r * math.cos(a), v[1] + r * math.sin(a)]

    def step(self, kinds, arg1, arg2):
        p = self.p
        acc = [[0.0, 0.0] for _ in self.pos]
        bacc = [0.0, 0.0]
        for i, kind in enumerate(kinds):
            if kind == TURN:
                speed = math.hypot(*self.vel[i])
                m = arg1[i] * (1 + self.rng.uniform(-p.player_rand, p.player_rand))
                self.body[i] = (self.body[i] + m / (1 + p.inertia_moment * speed) + 180) % 360 - 180
            elif kind == DASH:
                power = min(arg1[i], self.stamina[i])
                d = round(arg2[i])
                rate = 0.4 + 0.6 * (1 - abs(d) / 90) if abs(d) <= 90 else 0.7 - 0.3 * (1 - (abs(d) - 90) / 90)
                a = self.effort[i] * power * rate * p.dash_power_rate
                r = math.radians(self.body[i] + d)
                acc[i] = [a * math.cos(r), a * math.sin(r)]
                self.stamina[i] -= power
            elif kind == KICK:
                dx, dy = self.ball[0] - self.pos[i][0], self.ball[1] - self.pos[i][1]
                centre = math.hypot(dx, dy)
                if centre <= p.kickable_distance:
                    diff = abs((math.degrees(math.atan2(dy, dx)) - self.body[i] + 180) % 360 - 180)
                    dist = max(centre - p.player_size - p.ball_size, 0.0)
                    ep = arg1[i] * p.kick_power_rate * (1 - 0.25 * diff / 180 - 0.25 * dist / p.kickable_margin)
                    r = math.radians(self.body[i] + arg2[i])
                    bacc[0] += ep * math.cos(r)
                    bacc[1] += ep * math.sin(r)
        for i in range(len(self.pos)):
            v = self.vel[i]
            a = acc[i]
            na = math.hypot(*a)
            if na > p.player_accel_max:
                a = [a[0] * p.player_accel_max / na, a[1] * p.player_accel_max / na]
            v = [v[0] + a[0], v[1] + a[1]]
            nv = math.hypot(*v)
            if nv > p.player_speed_max:
                v = [v[0] * p.player_speed_max / nv, v[1] * p.player_speed_max / nv]
            v = self._noise(v, p.player_rand)
            self.pos[i] = [self.pos[i][0] + v[0], self.pos[i][1] + v[1]]
            self.vel[i] = [v[0] * p.player_decay, v[1] * p.player_decay]
        v = [self.ball_vel[0] + bacc[0], self.ball_vel[1] + bacc[1]]
        nv = math.hypot(*v)
        if nv > p.ball_speed_max:
            v = [v[0] * p.ball_speed_max / nv, v[1] * p.ball_speed_max / nv]
        v = self._noise(v, p.ball_rand)
        self.ball = [self.ball[0] + v[0], self.ball[1] + v[1]]
        self.ball_vel = [v[0] * p.ball_decay, v[1] * p.ball_decay]
        rr = 2 * p.player_size
        for i in range(len(self.pos)):
            for j in range(i + 1, len(self.pos)):
                dx, dy = self.pos[j][0] - self.pos[i][0], self.pos[j][1] - self.pos[i][1]
                d = math.hypot(dx, dy)
                if d < rr:
                    n = (dx / d, dy / d) if d > 1e-6 else (1.0, 0.0)
                    h = 0.5 * (rr - d)
                    self.pos[j] = [self.pos[j][0] + h * n[0], self.pos[j][1] + h * n[1]]
                    self.pos[i] = [self.pos[i][0] - h * n[0], self.pos[i][1] - h * n[1]]
                    self.vel[i] = [-0.1 * self.vel[i][0], -0.1 * self.vel[i][1]]
                    self.vel[j] = [-0.1 * self.vel[j][0], -0.1 * self.vel[j][1]]
        for i in range(len(self.pos)):
            s = self.stamina[i]
            if s <= p.recover_dec_thr * p.stamina_max:
                self.recovery[i] = max(self.recovery[i] - p.recover_dec, p.recover_min)
            if s <= p.effort_dec_thr * p.stamina_max:
                self.effort[i] = max(self.effort[i] - p.effort_dec, p.effort_min)
            if s >= p.effort_inc_thr * p.stamina_max:
                self.effort[i] = min(self.effort[i] + p.effort_inc, 1.0)
            inc = max(min(self.recovery[i] * p.stamina_inc_max, p.stamina_max - s, self.capacity[i]), 0.0)
            self.stamina[i] += inc
            self.capacity[i] -= inc

    def percepts(self):
        """Each due player's view of flags, ball and players: distance quantised, direction rounded."""
        p = self.p
        out = []
        objects = self.flags + [self.ball] + self.pos
        for i, me in enumerate(self.pos):
            self.phase[i] += 1
            if self.phase[i] < p.view_interval_normal:
                continue
            self.phase[i] = 0
            face = self.body[i] + self.neck[i]
            seen = []
            for k, o in enumerate(objects):
                dx, dy = o[0] - me[0], o[1] - me[1]
                d = math.hypot(dx, dy) + 1e-10
                ang = (math.degrees(math.atan2(dy, dx)) - face + 180) % 360 - 180
                if abs(ang) < p.view_width_normal / 2:
                    q = p.quantize_step_l if k < len(self.flags) else p.quantize_step
                    qd = round(math.exp(round(math.log(d) / q) * q) / 0.1) * 0.1
                    seen.append((k, qd, round(ang)))
            out.append(seen)
        return out


def naive_rate(n: int, percepts: bool, seconds: float, seed: int = 0) -> float:
    """World-steps per second of the naive loop (it steps one world at a time, so batch does not matter)."""
    rng = random.Random(seed)
    world = NaiveWorld(n, rng)
    nrng = np.random.default_rng(seed)
    a = _actions(nrng, 1, 2 * n)
    kinds, arg1, arg2 = a.kind[0].tolist(), a.arg1[0].tolist(), a.arg2[0].tolist()
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds or steps < 3:
        world.step(kinds, arg1, arg2)
        if percepts:
            world.percepts()
        steps += 1
    return steps / (time.perf_counter() - t0)


def run(sizes=(1, 11), batches=BATCHES, seconds: float = 1.0, seed: int = 0, progress=None) -> list[dict]:
    results = []
    for n in sizes:
        for percepts in (False, True):
            naive = naive_rate(n, percepts, seconds, seed)
            for batch in batches:
                rate = vector_rate(n, batch, percepts, seconds, seed)
                row = {'players_per_side': n, 'batch': batch, 'percepts': percepts,
                       'world_steps_per_s': round(rate, 1), 'naive_world_steps_per_s': round(naive, 1),
                       'ratio': round(rate / naive, 2)}
                results.append(row)
                if progress:
                    progress(row)
    return results
