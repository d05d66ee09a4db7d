"""Training and evaluation of the learned intercept skill (il_skills.skills.intercept), supervised.

Situations: one player (left 1) somewhere in the middle of the pitch, the ball 3-25 m away in any direction,
rolling with a random velocity (up to 2.7 m/cycle, chosen so that the ball comes to rest inside the pitch),
every noise on. The player first lives through `warmup` cycles (dashing at a random power, its neck following
the ball) so that its world model has seen the ball move and it has a speed of its own; then the situation
is frozen and the net's inputs are read from that world model (never the truth).

Labels "come from trying actions and seeing soon after whether the ball was reached": each situation is
forked once per candidate interception time t_k (Simulator copies, noise on) and each fork plays its plan:
every cycle run, as motion.go_to does, to where the ball will be at cycle t_k (once that cycle has passed, to
the ball itself). The plan is carried out with the ball's true position and velocity, the knowledge labels
may use. The ground truth tells after how many cycles the ball was first within kickable distance; each of
the net's outputs learns its plan's time (failures within the horizon count as horizon + 10). Situations
that start kickable or that no plan reaches are left out.

Held-out figures: RMSE of the predicted times, and the regret (cycles lost against the best trial of the
situation) of the net's choice, of the analytic choice (the candidate nearest motion.interception_point's
time) and of always chasing (t = 0).

Evaluation (`il eval intercept`): new situations, played out once per policy from the same frozen state,
each policy deciding every cycle from the player's world model: the net, the analytic best
(motion.interception_point followed by motion.go_to) and the naive "run at the ball" (motion.go_to the
ball). Success: the ball within kickable distance (ground truth) within the horizon.
"""
from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from il_msgs_py.messages import Command, Dash
from il_msgs_py.server_params import ServerParams
from il_sim.core import physics

from .. import motion, nets
from ..skills import intercept as skill
from ..skills.base import hold
from .arena import Arena
from .common import (Hyperparameters, config_json, hp, number_list, plot_curves, progress, seed_everything, train_mlp,
                     wilson, writable_dir, write_metrics)


@dataclass
class Config(Hyperparameters):
    """Learn where to run to meet a moving ball (supervised, labels from forked trials)."""

    seed: int = hp(1, 'random seed (situations, noise, initial weights)', within='[0, inf)')
    out: Path = hp(nets.WEIGHTS_DIR, 'where intercept.npz, .metrics.json and .png are written')
    situations: int = hp(16000, 'training situations generated (each tried once per candidate)', within='[1, inf)')
    chunk: int = hp(250, 'situations simulated side by side', within='[1, inf)')
    horizon: int = hp(50, 'cycles a trial lasts: the ball must be reached within them', within='[1, inf)')
    warmup: int = hp(3, 'cycles the player lives through before a situation is frozen', within='[0, inf)')
    candidates: str = hp(','.join(str(t) for t in skill.DEFAULT_CANDIDATES),
                         'candidate interception times (cycles ahead on the predicted ball path), comma separated')
    hidden: str = hp('64,64', 'hidden layer sizes, comma separated')
    epochs: int = hp(60, 'training epochs', within='[1, inf)')
    lr: float = hp(3e-3, 'Adam learning rate', within='(0, inf)')
    batch_size: int = hp(128, 'minibatch size', within='[1, inf)')
    weight_decay: float = hp(1e-5, 'L2 weight decay', within='[0, inf)')
    eval_episodes: int = hp(400, 'situations of the evaluation written into the metrics', within='[0, inf)')
    eval_seed: int = hp(0, 'seed of the evaluation written into the metrics', within='[0, inf)')

    def relations(self) -> list[str | None]:
        return [number_list(self, 'hidden'), number_list(self, 'candidates', float, 0)]


PLAYER = 0              # player index of left 1 in a 1 v 0 arena
ANCHOR_DIST = (3.0, 25.0)
BALL_SPEED = (0.0, 2.7)
SELF_SPEED_POWER = (0.0, 100.0)


def candidates(cfg: Config) -> np.ndarray:
    return np.array([float(t) for t in str(cfg.candidates).split(',') if t.strip()])


# ---------------------------------------------------------------------------------------------------------
# situations

def sample_situations(rng: np.random.Generator, n: int, params) -> dict[str, np.ndarray]:
    """Initial truths (global = team frame of the left player): player pos/body, warm-up dash power, ball
    pos/vel. The ball comes to rest inside the pitch (no throw-ins or goal kicks in a trial)."""
    f = params.field
    hx, hy = f.pitch_length / 2 - 3.0, f.pitch_width / 2 - 3.0
    out = {k: np.zeros(n) for k in ('px', 'py', 'body', 'power', 'bx', 'by', 'bvx', 'bvy')}
    i = 0
    while i < n:
        px, py = rng.uniform(-30, 30), rng.uniform(-20, 20)
        d, a = rng.uniform(*ANCHOR_DIST), rng.uniform(-math.pi, math.pi)
        bx, by = px + d * math.cos(a), py + d * math.sin(a)
        s, va = rng.uniform(*BALL_SPEED), rng.uniform(-math.pi, math.pi)
        vx, vy = s * math.cos(va), s * math.sin(va)
        rest = 1.0 / (1.0 - params.ball_decay)
        if not (abs(bx) < hx and abs(by) < hy and abs(bx + vx * rest) < hx and abs(by + vy * rest) < hy):
            continue
        out['px'][i], out['py'][i], out['bx'][i], out['by'][i], out['bvx'][i], out['bvy'][i] = px, py, bx, by, vx, vy
        # the body anywhere up to 130 degrees off the ball, the neck on it: the ball starts in view
        out['body'][i] = motion.normalize(math.degrees(a) + rng.uniform(-130, 130))
        out['power'][i] = rng.uniform(*SELF_SPEED_POWER) if rng.random() < 0.7 else 0.0
        i += 1
    return out


def make_arena(sit: dict[str, np.ndarray], lo: int, hi: int, seed: int, warmup: int) -> Arena:
    """The situations lo..hi, placed, in play_on, after the warm-up cycles (world models up to date)."""
    n = hi - lo
    arena = Arena(n, 1, 0, seed=seed)
    sim = arena.sim
    sim.set_play_mode('play_on')
    for b in range(n):
        i = lo + b
        sim.place_player(0, 1, sit['px'][i], sit['py'][i], body=sit['body'][i], worlds=[b])
        sim.world.neck[b, PLAYER] = np.clip(motion.normalize(math.degrees(math.atan2(
            sit['by'][i] - sit['py'][i], sit['bx'][i] - sit['px'][i])) - sit['body'][i]), -90.0, 90.0)
        sim.place_ball(sit['bx'][i], sit['by'][i], sit['bvx'][i], sit['bvy'][i], worlds=[b])
    arena.reset_models()
    for t in range(warmup):
        arena.observe([PLAYER])
        cmds = {}
        for b in range(n):
            wm = arena.models[b][PLAYER]
            power = float(sit['power'][lo + b])
            cmds[(b, PLAYER)] = Command(cycle=wm.cycle, body=Dash(power) if power > 0 else None,
                                        turn_neck=skill.look_at_ball(wm, None))
        arena.step(cmds)
    arena.observe([PLAYER])
    return arena


def truth_gap(world) -> np.ndarray:
    """(B,) ground-truth distance from the player to the ball."""
    d = world.ball_pos - world.pos[:, PLAYER]
    return np.sqrt((d ** 2).sum(-1))


# ---------------------------------------------------------------------------------------------------------
# trials: every candidate as a fixed plan, on forks of the frozen situations

def try_candidates(arena: Arena, times: np.ndarray, horizon: int, tolerance: float = 0.3) -> np.ndarray:
    """(B, K) cycles until the ball was first within kickable distance (ground truth) when planning to meet
    the ball after each candidate number of cycles: every cycle the player runs, as motion.go_to does (turn
    when more than TURN_TOLERANCE off, else dash full power; the last metre dashed sideways), to where the ball
    will be at that moment (from the ball's true position and velocity: the plan is carried out with the
    knowledge the labels may use; once the moment has passed it chases the ball). inf: not within horizon."""
    B, K = arena.batch, len(times)
    p = arena.params
    sim = arena.sim.copy()
    idx = np.repeat(np.arange(B), K)
    sim.world = arena.sim.world.take(idx)
    sim.due = arena.sim.due[idx]
    w = sim.world
    when = np.tile(np.asarray(times, np.float64), B)
    reached = np.full(B * K, np.inf)
    reached[truth_gap(w) <= p.kickable_distance] = 0.0
    for t in range(1, horizon + 1):
        left = np.maximum(when - (t - 1), 0.0)
        roll = (1.0 - p.ball_decay ** left) / (1.0 - p.ball_decay)
        goal = w.ball_pos + w.ball_vel * roll[:, None]
        a = physics.Actions.idle(B * K, 1)
        rel = goal - w.pos[:, PLAYER]
        dist = np.sqrt((rel ** 2).sum(-1))
        direction = (np.degrees(np.arctan2(rel[:, 1], rel[:, 0])) - w.body[:, PLAYER] + 180.0) % 360.0 - 180.0
        speed = np.sqrt((w.vel[:, PLAYER] ** 2).sum(-1))
        off = np.abs(direction) > motion.TURN_TOLERANCE
        turn = off & (dist > 1.0)
        go = dist > tolerance
        a.kind[:, PLAYER] = np.where(~go, physics.NO_BODY, np.where(turn, physics.TURN, physics.DASH))
        a.arg1[:, PLAYER] = np.where(turn, np.clip(direction * (1.0 + p.inertia_moment * speed), -180, 180), 100.0)
        a.arg2[:, PLAYER] = np.where(turn | ~off, 0.0, direction)
        sim.step(a)
        now = (truth_gap(w) <= p.kickable_distance) & ~np.isfinite(reached)
        reached[now] = t
        if np.isfinite(reached).all():
            break
    return reached.reshape(B, K)


def generate(cfg: Config, n: int, seed: int, desc: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict]:
    """Of the n situations that some plan reached (and that did not start kickable): world-model features
    (N, F), trial times (N, K; inf: not reached) and the analytic choice (N,: index of the candidate nearest
    motion.interception_point's time)."""
    cands = candidates(cfg)
    K = len(cands)
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0]))
    sit = sample_situations(rng, n, ServerParams())
    xs, ts, an = [], [], []
    stats = {'situations': 0, 'reached_by_some': 0, 'kickable_at_start': 0}
    bar = progress(n, desc)
    for c, lo in enumerate(range(0, n, cfg.chunk)):
        hi = min(n, lo + cfg.chunk)
        arena = make_arena(sit, lo, hi, seed=seed * 100_003 + c, warmup=cfg.warmup)
        times = try_candidates(arena, cands, cfg.horizon)
        for b in range(hi - lo):
            stats['situations'] += 1
            wm = arena.models[b][PLAYER]
            if wm.ball is None or times[b].min() == 0 or wm.kickable():
                stats['kickable_at_start'] += 1
                continue
            if not np.isfinite(times[b]).any():
                continue
            stats['reached_by_some'] += 1
            xs.append(skill.features(wm)[0])
            ts.append(times[b])
            an.append(int(np.argmin(np.abs(cands - motion.interception_point(wm)[2]))))
        bar.update(hi - lo)
    bar.close()
    return (np.array(xs, np.float32).reshape(-1, len(skill.FEATURES)), np.array(ts).reshape(-1, K),
            np.array(an, np.int64), stats)


# ---------------------------------------------------------------------------------------------------------
# the policies compared by the evaluation (each one body command a cycle from the world model)

def _with_neck(wm, body):
    return Command(cycle=wm.cycle, body=body, turn_neck=skill.look_at_ball(wm, body))


def analytic_policy(wm):
    """The analytic best: run to motion.interception_point, re-planned every cycle."""
    if wm.ball is None or wm.ball.conf < 0.2:
        return hold(wm)
    x, y, _ = motion.interception_point(wm)
    body = motion.go_to(wm, x, y, tolerance=0.0)
    return _with_neck(wm, body if body is not None else motion.face(wm, wm.ball.x, wm.ball.y))


def naive_policy(wm):
    """Run at the ball."""
    if wm.ball is None or wm.ball.conf < 0.2:
        return hold(wm)
    body = motion.go_to(wm, wm.ball.x, wm.ball.y, tolerance=0.0)
    return _with_neck(wm, body)


def play_out(arena: Arena, policy, horizon: int) -> np.ndarray:
    """(B,) cycles until the ball was within kickable distance (ground truth), inf if not within horizon."""
    B = arena.batch
    p = arena.params
    reached = np.full(B, np.inf)
    reached[truth_gap(arena.sim.world) <= p.kickable_distance] = 0.0
    first = True
    for t in range(1, horizon + 1):
        active = [b for b in range(B) if not np.isfinite(reached[b])]
        if not active:
            break
        if not first:
            arena.observe([PLAYER], active)
        first = False
        arena.step({(b, PLAYER): policy(b, arena.models[b][PLAYER]) for b in active})
        now = (truth_gap(arena.sim.world) <= p.kickable_distance) & ~np.isfinite(reached)
        reached[now] = t
    return reached


def _summary(times: np.ndarray, horizon: int) -> dict:
    ok = times <= horizon
    n, s = len(times), int(ok.sum())
    lo, hi = wilson(s, n)
    return {'success': s, 'failure': n - s, 'rate': s / max(n, 1), 'rate_95': [lo, hi],
            'mean_cycles': float(times[ok].mean()) if s else None,
            'rate_within': {str(h): float((times <= h).mean()) for h in (10, 20, 30, 40, 50)}}


def evaluate(seed: int = 0, episodes: int | None = None, weights_dir: Path | None = None,
             horizon: int = 30, warmup: int = 3, chunk: int = 200) -> dict:
    """Success rate (the ball reached within `horizon` cycles) and mean cycles to reach (over the successes)
    of the net, the analytic best and the naive chase on the same situations, each played out by each
    policy from the same frozen state (for at least 50 cycles: rate_within gives the rates at 10..50 cycles).
    mean_cycles_common: over the situations all three reached within the horizon. The default horizon, 30
    cycles (3 s), is where the policies differ: within 50 cycles nearly every ball is reached by any of them."""
    episodes = 400 if episodes is None else int(episodes)
    net = skill.Intercept.load(weights_dir)
    players: dict[int, skill.Intercept] = {}     # one skill object per player, as in a match (it keeps a plan)

    def net_policy(b, wm):
        return players.setdefault(b, skill.Intercept(net.net)).act(wm, {})

    policies = {'net': net_policy, 'analytic': lambda b, wm: analytic_policy(wm),
                'naive': lambda b, wm: naive_policy(wm)}
    rng = np.random.default_rng(np.random.SeedSequence([seed, 1]))
    sit = sample_situations(rng, episodes, ServerParams())
    times = {k: [] for k in policies}
    for c, lo in enumerate(range(0, episodes, chunk)):
        hi = min(episodes, lo + chunk)
        base = make_arena(sit, lo, hi, seed=seed * 100_003 + 50_000 + c, warmup=warmup)
        for name, pol in policies.items():
            players.clear()
            times[name].append(play_out(copy.deepcopy(base), pol, max(horizon, 50)))
    times = {k: np.concatenate(v) for k, v in times.items()}
    common = np.logical_and.reduce([v <= horizon for v in times.values()])
    out = {}
    for k, v in times.items():
        out[k] = _summary(v, horizon)
        out[k]['mean_cycles_common'] = float(v[common].mean()) if common.any() else None
    out['episodes'] = episodes
    out['horizon'] = horizon
    out['seed'] = seed
    return out


# ---------------------------------------------------------------------------------------------------------

def train(cfg: Config) -> dict:
    writable_dir(cfg.out)
    seed_everything(cfg.seed)
    t0 = time.time()
    x, times, analytic, stats = generate(cfg, cfg.situations, cfg.seed, 'intercept trials')
    gen_s = time.time() - t0
    hidden = tuple(int(h) for h in str(cfg.hidden).split(',') if h.strip())
    cands = candidates(cfg)
    scale = cfg.horizon + 10.0
    filled = np.where(np.isfinite(times), times, scale)
    meta = {'name': skill.NAME, 'features': list(skill.FEATURES), 'candidates': [float(a) for a in cands],
            'time_scale': scale, 'outputs': 'predicted cycles to the ball per candidate / time_scale',
            'trained_by': 'il_skills.training.intercept', 'seed': cfg.seed, 'recreate': f'il train {skill.NAME}'}
    t1 = time.time()
    net, curve = train_mlp(x, filled / scale, hidden=hidden, output='sigmoid', epochs=cfg.epochs, lr=cfg.lr,
                           batch_size=cfg.batch_size, seed=cfg.seed, weight_decay=cfg.weight_decay,
                           meta=meta, desc='intercept net')
    fit_s = time.time() - t1
    # held-out figures, on train_mlp's held-out split (the same permutation of the same seed)
    order = np.random.default_rng(cfg.seed).permutation(len(x))
    hold = order[:int(round(len(x) * 0.2))]
    pred = net(x[hold]) * scale
    rows, best = np.arange(len(hold)), filled[hold].min(1)

    def regret(choice):
        return float((filled[hold][rows, choice] - best).mean())

    out = Path(cfg.out)
    net.save(out / f'{skill.NAME}.npz')
    t2 = time.time()
    ev = evaluate(cfg.eval_seed, cfg.eval_episodes, out) if cfg.eval_episodes > 0 else None
    eval_s = time.time() - t2
    metrics = {
        'config': config_json(cfg),
        'dataset': dict(stats, samples=int(len(x)), trials=int(times.size), holdout=int(len(hold))),
        'holdout_loss': curve['holdout_loss'][-1], 'holdout_loss_first_epoch': curve['holdout_loss'][0],
        'holdout_rmse_cycles': float(np.sqrt(((pred - filled[hold]) ** 2).mean())),
        'holdout_regret_cycles': {'net': regret(pred.argmin(1)), 'analytic': regret(analytic[hold]),
                                  'chase': regret(np.zeros(len(hold), np.int64))},
        'evaluation': ev,
        'seconds': {'trials': round(gen_s, 1), 'fit': round(fit_s, 1), 'evaluation': round(eval_s, 1)},
    }
    write_metrics(out / f'{skill.NAME}.metrics.json', metrics)
    plot_curves(out / f'{skill.NAME}.png', 'intercept net: predicted cycles to the ball per plan',
                {'train loss': (curve['epoch'], curve['train_loss']),
                 'held-out loss': (curve['epoch'], curve['holdout_loss'])},
                'epoch', 'binary cross-entropy (soft targets)')
    return metrics
