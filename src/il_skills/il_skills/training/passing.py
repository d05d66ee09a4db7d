"""Train and evaluate the learned pass skill (the paper's "Passing - BPNN", Table 1).

Data (as the paper): a passer with the ball at its feet, one teammate 5-30 m away and one opponent, both of
them running the learned intercept skill (skills/intercept.py). The passer kicks the ball at the teammate's
believed position (no lead: the teammate stands) with motion.kick_to so that it would arrive at `end_speed`
m/cycle (1.2 by default: still a ball a receiver stops with one kick; with the learned intercept, 1500
training situations each, 0.8 / 1.0 / 1.2 / 1.5 m/cycle gave 80.8 / 83.4 / 84.4 / 84.8% successful passes:
slower balls are caught up by the opponent, faster ones gain little); long passes are limited by the
kick's maximum. Then the teammate and the opponent both go for the ball, the passer watches.
Ground truth decides: success when a teammate has the ball within kickable distance before the opponent
(the nearer one wins a tie), failure when the opponent gets there first, the ball leaves the field (or play
stops), or nobody has it after `horizon` cycles. The net's inputs are what the PASSER's world model (its
visual data) says at the moment of the kick (skills.passing.features): teammate distance and direction
(relative to the passer's body), opponent distance and direction (relative to the teammate's direction),
in the mirror form. Ground truth only labels the outcome and tells which of the passer's tracks is the
teammate and which the opponent. Every noise source is on; every player acts through its own WorldModel.

Placement: the passer anywhere on the field facing a random way, the ball 0.55 m in front of it, the
teammate within 35 degrees of its body (so in its 90-degree view cone), the opponent in the view cone as
well: with probability `lane_fraction` near the passing lane (a random point of the segment passer ->
1.3 x teammate, moved up to `lane_width` m sideways), else anywhere in the cone 2-40 m away. Receivers stand
facing the ball. Before the kick every player watches for `warmup` cycles (two visuals of the passer) so that
the world models have settled.

Evaluation (Table 1, `il eval pass`): three teammates (5-30 m, within 40 degrees of the body) and three
opponents (anywhere in the view cone, 2-40 m) in the passer's view; the net's max-min receiver against a
random receiver on the same situations. After the warm-up each situation is forked into one copy per
teammate; in copy k the passer kicks at teammate k as its world model has it, teammate k and all three
opponents run the learned intercept, the other two teammates watch (a pass any teammate gets first is a
success). The net's and the random choice's outcomes are read off the copies of their receivers; both
choose among the teammates the passer knows. Also reported: the oracle (some teammate would have been
right) and the random choice's expected rate (mean over its candidates).
"""
from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from il_msgs_py.messages import Command

from .. import motion, nets
from ..skills import base
from ..skills import passing as skill
from .arena import Arena
from .common import (LOWER_DIR_HELP, Hyperparameters, config_json, evaluated_lower_dir, hp, learned_intercept,
                     lower_dir_problem, plot_curves, progress, seed_everything, train_mlp, wilson, writable_dir,
                     write_metrics)
from il_sim.core.params import NoiseConfig
from il_sim.core.state import PLAY_MODE

NAME = 'pass'
PAPER = {'net': 0.839, 'random': 0.772}
VIEW_HALF = 40.0        # degrees: everything placed this far off the passer's body at most (cone: 45)
EVAL_LANE_FRACTION = 0.0     # Table-1 opponents: anywhere in the view cone (none placed on a lane on purpose)
BALL_AHEAD = 0.55       # m: the ball in front of the passer's body (well within kickable distance)


@dataclass
class Config(Hyperparameters):
    """Learn P(pass success) from (teammate distance, direction, opponent distance, direction)."""

    seed: int = hp(0, 'random seed (simulation and training)', within='[0, inf)')
    out: Path = hp(nets.WEIGHTS_DIR, 'where the weights, metrics and learning curve are written')
    episodes: int = hp(4000, 'pass situations played out for the data set', within='[1, inf)')
    batch: int = hp(250, 'worlds simulated at once', within='[1, inf)')
    end_speed: float = hp(1.2, 'ball speed on arrival at the receiver, m/cycle (kick_to end_speed)', within='(0, inf)')
    horizon: int = hp(50, 'cycles after the kick before an unfinished pass counts as failed', within='[1, inf)')
    warmup: int = hp(4, 'cycles every player watches before the kick (world models settle)', within='[0, inf)')
    lane_fraction: float = hp(0.6, 'share of opponents placed near the passing lane', within='[0, 1]')
    lane_width: float = hp(6.0, 'how far sideways of the passing lane a lane opponent may stand, m', within='[0, inf)')
    hidden: int = hp(16, 'units per hidden layer', within='[1, inf)')
    layers: int = hp(2, 'hidden layers', within='[1, inf)')
    epochs: int = hp(300, 'training epochs (the paper: converged after 292 iterations)', within='[1, inf)')
    lr: float = hp(3e-3, 'Adam learning rate', within='(0, inf)')
    batch_size: int = hp(128, 'minibatch size', within='[1, inf)')
    weight_decay: float = hp(1e-5, 'Adam weight decay', within='[0, inf)')
    holdout: float = hp(0.2, 'share of the situations held out to measure the error', within='(0, 1)')
    intercept: str = hp('learned', "receivers' policy: 'learned' (skills/intercept.py) or 'analytic'",
                        choices=('learned', 'analytic'))
    lower_dir: str = hp('', "the learned receivers' intercept.npz: " + LOWER_DIR_HELP)
    eval_episodes: int = hp(1000, 'Table-1 situations evaluated after training (0: none)', within='[0, inf)')

    def relations(self) -> list[str | None]:
        return [lower_dir_problem(self)]


# ---------------------------------------------------------------------------------------------------------
# the receivers' intercept policy

class AnalyticIntercept:
    """Stand-in for the learned intercept (same call shape): run to motion.interception_point."""

    name = 'intercept'

    def act(self, wm, args: dict) -> Command:
        if wm.ball is None or wm.ball.conf < 0.2:
            return base.hold(wm)
        x, y, _ = motion.interception_point(wm)
        body = motion.go_to(wm, x, y, tolerance=0.3)
        return Command(cycle=wm.cycle, body=body) if body is not None else base.hold(wm)


def intercept_policy(kind: str = 'learned', lower_dir=''):
    """(policy object with act(wm, args), description). 'learned': the intercept skill with lower_dir's
    intercept.npz when it is there, else the shipped one (common.learned_intercept)."""
    if kind == 'analytic':
        return AnalyticIntercept(), 'analytic stand-in (motion.interception_point + go_to)'
    if kind != 'learned':
        raise ValueError(f"intercept must be 'learned' or 'analytic', got {kind!r}")
    return learned_intercept(lower_dir)


# ---------------------------------------------------------------------------------------------------------
# situations

@dataclass
class Situation:
    """One pass situation, global frame (passer on the left team): passer (x, y, body), mates, opponents."""

    passer: tuple[float, float, float]
    mates: list[tuple[float, float]]
    opps: list[tuple[float, float]]


def _inside(x: float, y: float, margin: float, params) -> bool:
    f = params.field
    return abs(x) <= f.pitch_length / 2 - margin and abs(y) <= f.pitch_width / 2 - margin


def _polar(x, y, d, a):
    return x + d * math.cos(math.radians(a)), y + d * math.sin(math.radians(a))


def _in_cone(px, py, body, x, y) -> bool:
    d = math.hypot(x - px, y - py)
    return d >= 1.5 and abs(motion.normalize(math.degrees(math.atan2(y - py, x - px)) - body)) <= VIEW_HALF + 3.0


def _opponent(rng, px, py, body, mate, lane_fraction, lane_width, params, taken):
    """An opponent in the passer's view cone: near the lane to `mate` or anywhere in the cone."""
    for _ in range(200):
        if rng.random() < lane_fraction:
            u = rng.uniform(0.1, 1.3)
            mx, my = mate
            lx, ly = px + u * (mx - px), py + u * (my - py)
            dx, dy = mx - px, my - py
            n = math.hypot(dx, dy)
            s = rng.uniform(-lane_width, lane_width)
            x, y = lx - s * dy / n, ly + s * dx / n
        else:
            x, y = _polar(px, py, rng.uniform(2.0, 40.0), body + rng.uniform(-VIEW_HALF - 3, VIEW_HALF + 3))
        if _inside(x, y, 1.0, params) and _in_cone(px, py, body, x, y) and all(
                math.hypot(x - a, y - b) > 1.2 for a, b in taken):
            return x, y
    return None


def sample_situation(rng, params, n_mates: int, n_opps: int, lane_fraction: float, lane_width: float,
                     mate_cone: float = 35.0) -> Situation:
    while True:
        f = params.field
        px = rng.uniform(-f.pitch_length / 2 + 8, f.pitch_length / 2 - 8)
        py = rng.uniform(-f.pitch_width / 2 + 5, f.pitch_width / 2 - 5)
        body = rng.uniform(-180.0, 180.0)
        mates = []
        for _ in range(50 * n_mates):
            x, y = _polar(px, py, rng.uniform(5.0, 30.0), body + rng.uniform(-mate_cone, mate_cone))
            if _inside(x, y, 2.0, params) and all(math.hypot(x - a, y - b) > 4.0 for a, b in mates):
                mates.append((x, y))
                if len(mates) == n_mates:
                    break
        if len(mates) < n_mates:
            continue
        opps = []
        taken = list(mates) + [(px, py)]
        for _ in range(n_opps):
            o = _opponent(rng, px, py, body, mates[rng.integers(n_mates)], lane_fraction, lane_width, params,
                          taken)
            if o is None:
                break
            opps.append(o)
            taken.append(o)
        if len(opps) == n_opps:
            return Situation((px, py, body), mates, opps)


def place(arena: Arena, situations: list[Situation], rng) -> None:
    """Put every world's players and ball where its situation says, play_on, fresh world models."""
    sim = arena.sim
    w = sim.world
    for b, s in enumerate(situations):
        px, py, body = s.passer
        bx, by = _polar(px, py, BALL_AHEAD, body + rng.uniform(-10, 10))
        sim.place_player(0, 1, px, py, body, worlds=[b])
        sim.place_ball(bx, by, worlds=[b])
        for k, (x, y) in enumerate(s.mates):
            face = math.degrees(math.atan2(by - y, bx - x)) + rng.uniform(-15, 15)
            sim.place_player(0, k + 2, x, y, face, worlds=[b])
        for k, (x, y) in enumerate(s.opps):
            face = math.degrees(math.atan2(by - y, bx - x)) + rng.uniform(-15, 15)
            sim.place_player(1, k + 1, x, y, face, worlds=[b])
    # everyone's view starts at a random phase of the 2-cycle view interval, as in a match
    w.view_phase[:] = rng.integers(0, 2, size=w.view_phase.shape)
    w.view_phase[:, 0] = 0      # the passer's visuals come after steps 2, 4, ...: fresh at the kick
    sim.set_play_mode('play_on')
    arena.reset_models()


def warm_up(arena: Arena, cycles: int) -> None:
    """Everyone watches (receivers face the ball, the passer keeps still) for a few cycles."""
    players = list(range(arena.n_players))
    for _ in range(cycles):
        arena.observe(players)
        cmds = {}
        for b in range(arena.batch):
            for p in players[1:]:
                cmds[(b, p)] = base.hold(arena.models[b][p])
        arena.step(cmds)
    arena.observe(players)


def fork_worlds(arena: Arena, worlds: list[int]) -> Arena:
    """Arena.fork for several worlds at once: a new arena whose world k is a copy of arena world worlds[k]
    (state, view phase, world models and last commands), to play the same situations out several ways."""
    twin = copy.copy(arena)
    twin.sim = copy.copy(arena.sim)
    twin.sim.rng = copy.deepcopy(arena.sim.rng)
    twin.sim.vision_rng = copy.deepcopy(arena.sim.vision_rng)
    twin.sim.world = arena.sim.world.take(worlds)
    twin.sim.due = arena.sim.due[worlds]
    twin.sim._heard = {}
    twin.models = [copy.deepcopy(arena.models[b]) for b in worlds]
    twin.last = [list(arena.last[b]) for b in worlds]
    twin._visual = None
    return twin


def tracked(wm, players, x: float, y: float, unum: int | None = None):
    """The track of a known player matching the truth (x, y team frame): by number, else the nearest."""
    known = skill.known(players)
    if unum is not None:
        named = [t for t in known if t.unum == unum]
        if named:
            return max(named, key=lambda t: t.conf)
    if not known:
        return None
    t = min(known, key=lambda t: math.hypot(t.x - x, t.y - y))
    return t if math.hypot(t.x - x, t.y - y) < 5.0 else None


def play_out(arena: Arena, receiver: np.ndarray, targets: list, policy, end_speed: float,
             horizon: int) -> tuple[np.ndarray, np.ndarray]:
    """Kick (world b: the passer kicks at targets[b], a TrackedPlayer of its own model, or None: no pass)
    and play on: receiver[b] (player index) and every opponent intercept, other teammates watch.
    Returns (success (B,) bool, cycles (B,) int)."""
    B, P = arena.batch, arena.n_players
    w = arena.sim.world
    n_left = w.n_left
    kd = arena.params.kickable_distance
    half_l = arena.params.field.pitch_length / 2
    half_w = arena.params.field.pitch_width / 2
    outcome = np.full(B, -1)
    cycles = np.zeros(B, int)
    kick = {}
    for b in range(B):
        t = targets[b]
        if t is None:
            outcome[b] = 0
            continue
        kick[(b, 0)] = Command(cycle=arena.models[b][0].cycle, body=skill.kick_towards(arena.models[b][0], t,
                                                                                       end_speed))
    arena.step(kick)
    for t in range(1, horizon + 1):
        # ground truth: who has the ball
        d = np.linalg.norm(w.pos - w.ball_pos[:, None, :], axis=-1)              # (B, P)
        d_mate = d[np.arange(B), receiver]
        others = d[:, 1:n_left].min(axis=1) if n_left > 1 else np.full(B, np.inf)
        d_mate = np.minimum(d_mate, others)
        d_opp = d[:, n_left:].min(axis=1)
        got_m = d_mate <= kd
        got_o = d_opp <= kd
        out = (np.abs(w.ball_pos[:, 0]) > half_l) | (np.abs(w.ball_pos[:, 1]) > half_w) | (
            w.play_mode != PLAY_MODE['play_on'])
        open_ = outcome < 0
        win = open_ & got_m & (~got_o | (d_mate < d_opp))
        lose = open_ & ~win & (got_o | out)
        outcome[win] = 1
        outcome[lose] = 0
        cycles[win | lose] = t
        live = np.flatnonzero(outcome < 0)
        if len(live) == 0 or t == horizon:
            break
        players = sorted({int(r) for r in receiver[live]} | set(range(1, P)))
        arena.observe(players, live)
        cmds = {}
        for b in live:
            for p in range(1, P):
                wm = arena.models[b][p]
                if p == receiver[b] or p >= n_left:
                    cmds[(b, p)] = policy.act(wm, {})
                else:
                    cmds[(b, p)] = base.hold(wm)
        arena.step(cmds)
    cycles[outcome < 0] = horizon
    return outcome == 1, cycles


# ---------------------------------------------------------------------------------------------------------
# data

def generate(cfg: Config, rng, policy, episodes: int, desc: str = 'passes') -> dict:
    """Play out `episodes` one-teammate-one-opponent passes; returns features (N, 4), labels (N,) and counts."""
    xs, ys = [], []
    skipped = 0
    bar = progress(episodes, desc)
    done = 0
    while done < episodes:
        B = min(cfg.batch, episodes - done)
        arena = Arena(B, 2, 1, seed=int(rng.integers(2 ** 31)), noise=NoiseConfig())
        sits = [sample_situation(rng, arena.params, 1, 1, cfg.lane_fraction, cfg.lane_width) for _ in range(B)]
        place(arena, sits, rng)
        warm_up(arena, cfg.warmup)
        targets, feats = [], []
        for b, s in enumerate(sits):
            wm = arena.models[b][0]
            mate = tracked(wm, wm.teammates, *s.mates[0], unum=2)
            opp = tracked(wm, wm.opponents, *s.opps[0])
            if mate is None or opp is None or not wm.kickable():
                targets.append(None)
                feats.append(None)
                continue
            targets.append(mate)
            feats.append(skill.features(wm, mate, opp))
        ok, _ = play_out(arena, np.ones(B, int), targets, policy, cfg.end_speed, cfg.horizon)
        for b in range(B):
            if feats[b] is None:
                skipped += 1
            else:
                xs.append(feats[b])
                ys.append(float(ok[b]))
        done += B
        bar.update(B)
    bar.close()
    return {'x': np.array(xs, np.float32), 'y': np.array(ys, np.float32), 'skipped': skipped}


def train(cfg: Config) -> dict:
    writable_dir(cfg.out)
    rng = seed_everything(cfg.seed)
    t0 = time.time()
    policy, policy_desc = intercept_policy(cfg.intercept, cfg.lower_dir)
    data = generate(cfg, rng, policy, cfg.episodes)
    t_data = time.time() - t0
    x, y = data['x'], data['y']
    meta = {
        'name': NAME, 'features': list(skill.FEATURES), 'end_speed': cfg.end_speed,
        'feature_min': [float(v) for v in x.min(axis=0)], 'feature_max': [float(v) for v in x.max(axis=0)],
        'intercept': policy_desc, 'config': config_json(cfg),
        'recreate': 'il train pass',
    }
    t1 = time.time()
    net, curve = _fit(cfg, x, y, meta)
    t_train = time.time() - t1
    net.save(cfg.out / f'{NAME}.npz')
    pred = net(x)[:, 0]
    metrics = {
        'name': NAME, 'config': config_json(cfg), 'intercept': policy_desc,
        'dataset': {'situations': int(len(x)), 'skipped': int(data['skipped']),
                    'success_rate': float(y.mean())},
        'holdout_error': curve['holdout_error'][-1], 'holdout_loss': curve['holdout_loss'][-1],
        'train_error': curve['train_error'][-1],
        'majority_error': float(min(y.mean(), 1 - y.mean())),
        'brier': float(((pred - y) ** 2).mean()),
        'best_epoch_holdout_error': float(min(curve['holdout_error'])),
        'data_seconds': round(t_data, 1), 'train_seconds': round(t_train, 1),
    }
    plot_curves(cfg.out / f'{NAME}.png', 'pass BPNN: P(success) from teammate / opponent distance, direction',
                {'train loss': (curve['epoch'], curve['train_loss']),
                 'held-out loss': (curve['epoch'], curve['holdout_loss']),
                 'held-out error': (curve['epoch'], curve['holdout_error'])},
                'epoch', 'cross-entropy / error', reference={'majority error': metrics['majority_error']})
    if cfg.eval_episodes:
        t2 = time.time()
        metrics['evaluation'] = evaluate(cfg.seed + 1, cfg.eval_episodes, cfg.out, intercept=cfg.intercept,
                                         lower_dir=cfg.lower_dir)
        metrics['eval_seconds'] = round(time.time() - t2, 1)
    write_metrics(cfg.out / f'{NAME}.metrics.json', metrics)
    return metrics


def _fit(cfg: Config, x: np.ndarray, y: np.ndarray, meta: dict):
    return train_mlp(x, y[:, None], hidden=(cfg.hidden,) * cfg.layers, output='sigmoid', epochs=cfg.epochs,
                     lr=cfg.lr, batch_size=cfg.batch_size, seed=cfg.seed, weight_decay=cfg.weight_decay,
                     holdout=cfg.holdout, meta=meta, desc='train pass')



# ---------------------------------------------------------------------------------------------------------
# evaluation: Table 1

def evaluate(seed: int, episodes: int | None = None, weights_dir: Path | None = None,
             intercept: str = 'learned', batch: int = 100, end_speed: float | None = None,
             lane_fraction: float = EVAL_LANE_FRACTION, lower_dir=None) -> dict:
    """Three teammates and three opponents in the passer's view cone: the net's max-min receiver against a
    random receiver on the same situations; the learned receivers and opponents run lower_dir's intercept
    weights (default: weights_dir's) when there are some, else the shipped ones. Prints nothing; returns the
    Table-1 figures."""
    episodes = 1000 if episodes is None else int(episodes)
    rng = np.random.default_rng(seed)
    passer = skill.Pass.load(weights_dir)
    policy, policy_desc = intercept_policy(intercept, evaluated_lower_dir(weights_dir, lower_dir))
    speed = passer.end_speed if end_speed is None else end_speed
    trained = passer.net.meta.get('config', {})
    horizon, warmup = int(trained.get('horizon', 50)), int(trained.get('warmup', 4))
    counts = {'net': 0, 'random': 0, 'oracle': 0, 'mean_choice': 0.0, 'n': 0}
    done = 0
    bar = progress(episodes, 'eval pass')
    while done < episodes:
        B = min(batch, episodes - done)
        arena = Arena(B, 4, 3, seed=int(rng.integers(2 ** 31)), noise=NoiseConfig())
        sits = [sample_situation(rng, arena.params, 3, 3, lane_fraction, 6.0, mate_cone=VIEW_HALF)
                for _ in range(B)]
        place(arena, sits, rng)
        warm_up(arena, warmup)
        # the passer's view of each teammate (copy k of a situation passes to teammate k)
        targets, net_choice = [], []
        for b, s in enumerate(sits):
            wm = arena.models[b][0]
            tracks = [tracked(wm, wm.teammates, x, y, unum=k + 2) for k, (x, y) in enumerate(s.mates)]
            targets.extend(tracks)
            # the net and the random choice pick from the same candidates: the teammates the passer knows
            cand = [k for k in range(3) if tracks[k] is not None]
            if not cand or not wm.kickable():
                net_choice.append(-1)
                continue
            _, S = passer.choose_receiver(wm, [tracks[k] for k in cand], skill.known(wm.opponents))
            net_choice.append(cand[skill.max_min(S)])
        twin = fork_worlds(arena, [b for b in range(B) for _ in range(3)])
        receiver = np.array([k + 1 for _ in range(B) for k in range(3)])
        ok, _ = play_out(twin, receiver, targets, policy, speed, horizon)
        ok = ok.reshape(B, 3)
        for b in range(B):
            # the random choice: uniform over the teammates the passer knows (those the net chooses from)
            cand = [k for k in range(3) if targets[3 * b + k] is not None]
            r = int(cand[rng.integers(len(cand))]) if cand else -1
            nc = net_choice[b]
            counts['net'] += int(ok[b, nc]) if nc >= 0 else 0
            counts['random'] += int(ok[b, r]) if r >= 0 else 0
            counts['oracle'] += int(ok[b].any())
            counts['mean_choice'] += float(ok[b, cand].mean()) if cand else 0.0
        counts['n'] += B
        done += B
        bar.update(B)
    bar.close()
    n = counts['n']

    def row(s):
        lo, hi = wilson(s, n)
        return {'success': int(s), 'failure': int(n - s), 'rate': round(s / n, 4),
                'interval': [round(lo, 4), round(hi, 4)]}

    return {'net': row(counts['net']), 'random': row(counts['random']), 'paper': dict(PAPER),
            'difference': round((counts['net'] - counts['random']) / n, 4),
            'oracle_rate': round(counts['oracle'] / n, 4),
            'random_expected_rate': round(counts['mean_choice'] / n, 4),
            'episodes': n, 'seed': seed, 'end_speed': speed, 'intercept': policy_desc}
