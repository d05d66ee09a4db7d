"""Training and evaluation of the learned shoot skill (il_skills.skills.shoot), supervised.

Situations: the shooter (left 1) with the ball kickable (0.4-0.9 m from its centre, within 40 degrees of
its body, which points roughly at the goal) at a random spot 8-30 m in front of the opponents' goal line and
within 20 m of the centre line, the opponents' goalie (right 1) between the ball and the goal: 0.5-4 m out
from the goal centre along the line to the ball, up to 4.5 m to either side of it, facing the ball. Both live
through `warmup` still cycles, so that their world models have seen each other and the ball; then the
situation is frozen and the shooter's world model gives the net's inputs (never the truth).

Labels "come from trying actions and seeing soon after": each situation is forked once per aim point (the whole
arena, the goalie's world model included) and the shooter kicks at full power with motion.kick_to towards it;
from the next cycle the goalie plays: it catches (Catch towards the ball) when its model's ball is within
catchable_area_l, else runs the learned intercept skill (intercept.npz from `lower_dir` when it is there, else
the shipped one), deciding every cycle from its own world model. The label of the aim is whether the referee
gave a goal to the shooter's side (ground truth: the score, play mode goal_l) within the horizon; a catch, a
ball out, or the horizon end the trial. Every output of the net is trained on its aim's outcome.

Evaluation (`il eval shoot`): new situations, each tried with every aim the same way; the goal rate of the
net's choice (argmax P(goal)), of aiming at the goal centre and of a random aim point (seeded), with 95% Wilson
intervals, plus the rate of the best aim in hindsight (any aim that scored) for scale.
"""
from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from il_msgs_py.messages import Catch, Command
from il_msgs_py.server_params import ServerParams
from il_sim.core.state import LEFT, PLAY_MODE, RIGHT

from .. import motion, nets
from ..skills import intercept as intercept_skill
from ..skills import shoot as skill
from ..skills.base import hold
from .arena import Arena
from .common import (LOWER_DIR_HELP, Hyperparameters, config_json, evaluated_lower_dir, hp, learned_intercept,
                     lower_dir_problem, number_list, plot_curves, progress, seed_everything, train_mlp, wilson,
                     writable_dir, write_metrics)


@dataclass
class Config(Hyperparameters):
    """Learn where to aim a shot against a goalie that intercepts (supervised, labels from forked trials)."""

    seed: int = hp(1, 'random seed (situations, noise, initial weights)', within='[0, inf)')
    out: Path = hp(nets.WEIGHTS_DIR, 'where shoot.npz, .metrics.json and .png are written')
    lower_dir: str = hp('', 'the goalie\'s intercept.npz: ' + LOWER_DIR_HELP)
    situations: int = hp(2400, 'training situations generated (each tried once per aim)', within='[1, inf)')
    chunk: int = hp(100, 'situations simulated side by side (times the aims)', within='[1, inf)')
    horizon: int = hp(40, 'cycles a trial lasts at most', within='[1, inf)')
    warmup: int = hp(3, 'still cycles before a situation is frozen', within='[0, inf)')
    hidden: str = hp('64,64', 'hidden layer sizes, comma separated')
    epochs: int = hp(150, 'training epochs', within='[1, inf)')
    lr: float = hp(2e-3, 'Adam learning rate', within='(0, inf)')
    batch_size: int = hp(64, 'minibatch size', within='[1, inf)')
    weight_decay: float = hp(1e-4, 'L2 weight decay', within='[0, inf)')
    eval_episodes: int = hp(400, 'situations of the evaluation written into the metrics', within='[0, inf)')
    eval_seed: int = hp(0, 'seed of the evaluation written into the metrics', within='[0, inf)')

    def relations(self) -> list[str | None]:
        return [number_list(self, 'hidden'), lower_dir_problem(self)]


SHOOTER, GOALIE = 0, 1      # player indices in a 1 v 1 arena
AIMS = np.array(skill.DEFAULT_AIMS)


# ---------------------------------------------------------------------------------------------------------
# situations

def sample_situations(rng: np.random.Generator, n: int, params: ServerParams) -> dict[str, np.ndarray]:
    """Initial truths in the global frame (= the shooter's team frame): ball, shooter, goalie."""
    f = params.field
    gx = f.pitch_length / 2
    out = {k: np.zeros(n) for k in ('bx', 'by', 'sx', 'sy', 'sbody', 'kx', 'ky', 'kbody')}
    for i in range(n):
        bx, by = gx - rng.uniform(8.0, 30.0), rng.uniform(-20.0, 20.0)
        goal_dir = math.degrees(math.atan2(-by, gx - bx))
        body = goal_dir + rng.uniform(-30.0, 30.0)
        d, a = rng.uniform(0.4, 0.9), body + rng.uniform(-40.0, 40.0)     # the ball relative to the shooter
        sx, sy = bx - d * math.cos(math.radians(a)), by - d * math.sin(math.radians(a))
        ux, uy = (bx - gx) / math.hypot(bx - gx, by), by / math.hypot(bx - gx, by)   # goal centre -> ball
        r, side = rng.uniform(0.5, 4.0), rng.uniform(-4.5, 4.5)
        kx, ky = gx + r * ux - side * uy, r * uy + side * ux
        kx = min(kx, gx - 0.3)
        out['bx'][i], out['by'][i], out['sx'][i], out['sy'][i], out['sbody'][i] = bx, by, sx, sy, body
        out['kx'][i], out['ky'][i] = kx, ky
        out['kbody'][i] = math.degrees(math.atan2(by - ky, bx - kx))
    return out


def make_arena(sit: dict[str, np.ndarray], lo: int, hi: int, seed: int, warmup: int) -> Arena:
    """Situations lo..hi placed, in play_on, after the still warm-up cycles (both world models up to date)."""
    n = hi - lo
    arena = Arena(n, 1, 1, seed=seed)
    sim = arena.sim
    sim.set_play_mode('play_on')
    for b in range(n):
        i = lo + b
        sim.place_player(LEFT, 1, sit['sx'][i], sit['sy'][i], body=sit['sbody'][i], worlds=[b])
        sim.place_player(RIGHT, 1, sit['kx'][i], sit['ky'][i], body=sit['kbody'][i], worlds=[b])
        sim.place_ball(sit['bx'][i], sit['by'][i], worlds=[b])
    arena.reset_models()
    for _ in range(warmup):
        arena.observe([SHOOTER, GOALIE])
        arena.step({})
    arena.observe([SHOOTER, GOALIE])
    return arena


def fork_all(arena: Arena, copies: int) -> Arena:
    """An arena of every world repeated `copies` times in a row (world b -> b * copies .. + copies - 1),
    world models and all."""
    twin = copy.copy(arena)
    idx = np.repeat(np.arange(arena.batch), copies)
    twin.sim = arena.sim.copy()
    twin.sim.world = arena.sim.world.take(idx)
    twin.sim.due = arena.sim.due[idx]
    twin.models = [copy.deepcopy(arena.models[b]) for b in idx]
    twin.last = [list(arena.last[b]) for b in idx]
    twin._visual = None
    return twin


# ---------------------------------------------------------------------------------------------------------
# the goalie and the trials

class Goalie:
    """The opponents' goalie of the trials: catch when the model's ball is within catchable_area_l (and the
    rules allow: inside its penalty area), else the learned intercept; one plan per world."""

    def __init__(self, net: nets.MLP):
        self.net = net
        self.skills: dict[int, intercept_skill.Intercept] = {}

    def __call__(self, b: int, wm) -> Command:
        ball = wm.ball
        if ball is None or ball.conf < 0.2:
            return hold(wm)
        dist, direction = wm.ball_relative()
        if dist <= wm.params.catchable_area_l - 0.05:
            return Command(cycle=wm.cycle, body=Catch(direction))
        return self.skills.setdefault(b, intercept_skill.Intercept(self.net)).act(wm, {})


def try_aims(arena: Arena, goalie_net: nets.MLP, horizon: int) -> np.ndarray:
    """(B, K) 1 where the full-power shot at aim k scored within the horizon, else 0."""
    K = len(AIMS)
    big = fork_all(arena, K)
    n = big.batch
    gx = big.params.field.pitch_length / 2
    kicks = {}
    for w in range(n):
        wm = big.models[w][SHOOTER]
        kicks[(w, SHOOTER)] = Command(cycle=wm.cycle, body=motion.kick_to(
            wm, gx, float(AIMS[w % K]), end_speed=big.params.ball_speed_max))
    start = big.sim.world.score[:, LEFT].copy()
    big.step(kicks)
    goalie = Goalie(goalie_net)
    on = PLAY_MODE['play_on']
    for _ in range(horizon - 1):
        active = [w for w in range(n) if big.sim.world.play_mode[w] == on]
        if not active:
            break
        big.observe([GOALIE], active)
        big.step({(w, GOALIE): goalie(w, big.models[w][GOALIE]) for w in active})
    return (big.sim.world.score[:, LEFT] > start).astype(np.float32).reshape(arena.batch, K)


def generate(cfg: Config, goalie_net: nets.MLP, n: int, seed: int, desc: str, salt: int = 0):
    """Shooter features (N, F), the mirror signs (N,) and the outcomes per aim in the real order (N, K), against
    a goalie intercepting with goalie_net."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, salt]))
    sit = sample_situations(rng, n, ServerParams())
    xs, signs, ys = [], [], []
    bar = progress(n, desc)
    for c, lo in enumerate(range(0, n, cfg.chunk)):
        hi = min(n, lo + cfg.chunk)
        arena = make_arena(sit, lo, hi, seed=seed * 100_003 + salt * 50_000 + c, warmup=cfg.warmup)
        goals = try_aims(arena, goalie_net, cfg.horizon)
        for b in range(hi - lo):
            x, sign = skill.features(arena.models[b][SHOOTER])
            xs.append(x)
            signs.append(sign)
            ys.append(goals[b])
        bar.update(hi - lo)
    bar.close()
    return np.array(xs, np.float32), np.array(signs), np.array(ys, np.float32)


def mirrored(y: np.ndarray, signs: np.ndarray) -> np.ndarray:
    """Outcomes per aim in the net's (mirrored) order."""
    return np.where(signs[:, None] > 0, y, y[:, ::-1])


# ---------------------------------------------------------------------------------------------------------
# evaluation

def _rate(goals: np.ndarray) -> dict:
    s, n = int(goals.sum()), len(goals)
    lo, hi = wilson(s, n)
    return {'success': s, 'failure': n - s, 'rate': s / max(n, 1), 'rate_95': [lo, hi]}


def evaluate(seed: int = 0, episodes: int | None = None, weights_dir: Path | None = None,
             horizon: int = 40, warmup: int = 3, chunk: int = 100, lower_dir=None) -> dict:
    """Goal rate of the net's aim, the goal centre and a random aim on the same situations (every aim is
    tried on a fork of each situation; each chooser's outcome is that of its aim). The goalie runs the
    intercept weights of lower_dir (default: weights_dir) when there are some, else the shipped ones."""
    episodes = 400 if episodes is None else int(episodes)
    shooter = skill.Shoot.load(weights_dir)
    lower_dir = evaluated_lower_dir(weights_dir, lower_dir)
    cfg = Config(lower_dir=lower_dir, horizon=horizon, warmup=warmup, chunk=chunk)
    goalie, goalie_desc = learned_intercept(lower_dir)
    x, signs, y = generate(cfg, goalie.net, episodes, seed, 'shoot evaluation', salt=1)
    p = shooter.net(x)
    p = np.where(signs[:, None] > 0, p, p[:, ::-1])
    rows = np.arange(len(y))
    net_k = p.argmax(1)
    centre_k = np.full(len(y), int(np.argmin(np.abs(AIMS))))
    random_k = np.random.default_rng(np.random.SeedSequence([seed, 2])).integers(0, len(AIMS), len(y))
    out = {'net': _rate(y[rows, net_k]), 'centre': _rate(y[rows, centre_k]), 'random': _rate(y[rows, random_k]),
           'best_in_hindsight': _rate(y.max(1)),
           'per_aim_rate': {f'{a:g}': float(r) for a, r in zip(AIMS, y.mean(0))},
           'episodes': episodes, 'horizon': horizon, 'seed': seed,
           'goalie_intercept_weights': goalie_desc}
    return out


# ---------------------------------------------------------------------------------------------------------

def train(cfg: Config) -> dict:
    writable_dir(cfg.out)
    seed_everything(cfg.seed)
    t0 = time.time()
    goalie, goalie_desc = learned_intercept(cfg.lower_dir)
    x, signs, y = generate(cfg, goalie.net, cfg.situations, cfg.seed, 'shoot trials')
    gen_s = time.time() - t0
    target = mirrored(y, signs)
    hidden = tuple(int(h) for h in str(cfg.hidden).split(',') if h.strip())
    meta = {'name': skill.NAME, 'features': list(skill.FEATURES), 'aims': [float(a) for a in AIMS],
            'outputs': 'P(goal | aim k), aims in the mirrored frame (shooter at y >= 0)',
            'goalie': goalie_desc + ' + catch',
            'trained_by': 'il_skills.training.shoot', 'seed': cfg.seed,
            'recreate': f'il train {skill.NAME}'}
    t1 = time.time()
    net, curve = train_mlp(x, target, hidden=hidden, output='sigmoid', epochs=cfg.epochs, lr=cfg.lr,
                           batch_size=cfg.batch_size, seed=cfg.seed, weight_decay=cfg.weight_decay,
                           meta=meta, desc='shoot net')
    fit_s = time.time() - t1
    # held-out figures on train_mlp's split: the goal rate of the net's choice against the baselines there
    order = np.random.default_rng(cfg.seed).permutation(len(x))
    hold_idx = order[:int(round(len(x) * 0.2))]
    ph = net(x[hold_idx])
    th = target[hold_idx]
    rows = np.arange(len(hold_idx))
    brier = float(((ph - th) ** 2).mean())
    base_brier = float(((target[order[len(hold_idx):]].mean(0) - th) ** 2).mean())
    out = Path(cfg.out)
    net.save(out / f'{skill.NAME}.npz')
    t2 = time.time()
    ev = evaluate(cfg.eval_seed, cfg.eval_episodes, out, lower_dir=cfg.lower_dir) if cfg.eval_episodes > 0 else None
    eval_s = time.time() - t2
    metrics = {
        'config': config_json(cfg),
        'dataset': {'situations': int(len(x)), 'trials': int(y.size), 'goals': int(y.sum()),
                    'goal_rate_per_aim': {f'{a:g}': float(r) for a, r in zip(AIMS, y.mean(0))},
                    'holdout': int(len(hold_idx))},
        'holdout_error': curve['holdout_error'][-1], 'holdout_loss': curve['holdout_loss'][-1],
        'holdout_loss_first_epoch': curve['holdout_loss'][0],
        'train_error': curve['train_error'][-1],
        'holdout_brier': brier, 'holdout_brier_of_per_aim_rates': base_brier,
        'holdout_goal_rate_of_choice': {
            'net': float(th[rows, ph.argmax(1)].mean()),
            'centre': float(th[:, int(np.argmin(np.abs(AIMS)))].mean()),
            'best_in_hindsight': float(th.max(1).mean())},
        'evaluation': ev,
        'seconds': {'trials': round(gen_s, 1), 'fit': round(fit_s, 1), 'evaluation': round(eval_s, 1)},
    }
    write_metrics(out / f'{skill.NAME}.metrics.json', metrics)
    plot_curves(out / f'{skill.NAME}.png', 'shoot net: P(goal | aim), 9 aims',
                {'train loss': (curve['epoch'], curve['train_loss']),
                 'held-out loss': (curve['epoch'], curve['holdout_loss']),
                 'held-out error': (curve['epoch'], curve['holdout_error'])},
                'epoch', 'binary cross-entropy / misclassification')
    return metrics
