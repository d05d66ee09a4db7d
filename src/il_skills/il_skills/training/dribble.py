"""Training and evaluation of the dribble skill: tabular Q-learning (Q-TD) against an intercepting opponent.

Scenario (one episode): the dribbler (left 1) stands with the ball at its feet in its own half or about
midfield (x in [x_min, x_max], |y| <= y_max), facing roughly the opponents' goal; one opponent (right 1)
stands ahead of it at random (opp_min..opp_max m away, within +-opp_spread degrees of the goal direction),
facing the ball. The opponent plays the learned intercept skill (il_skills.skills.intercept) through its own
world model, with the intercept.npz of `lower_dir` when it is there, else the shipped one (the metrics name
the file and its sha256). Both act through their world models; everything the dribbler decides on comes from
its world model, the outcome (distances, loss of the ball) from the truth.

A decision is taken whenever the dribbler's world model finds the ball kickable: the state of
skills.dribble (goal direction, opponent distance, opponent direction), an action (one of five dribble
directions), then skills.dribble.kick and chase cycles until the next decision. Rewards, in metres:

- every step: the distance the ball gained towards the centre of the opponents' goal, minus time_cost per
  cycle the step took;
- terminal: the ball lost (the opponent within kickable distance of it before the dribbler is; or the ball
  not back at the dribbler's feet within max_step_cycles): -loss_penalty; the ball out of play: -loss_penalty;
  the goal area reached (the ball inside the opponents' penalty area): +goal_bonus; the episode's cycle
  limit (max_cycles): nothing more (the ball was kept).

Q(s, a) += alpha_n (r + gamma max_a' Q(s', a') - Q(s, a)), no bootstrap at terminal states, alpha_n =
max(alpha, 1 / n(s, a)). Exploration: decision-based early on (the least-tried action of the state, ties by
chance, while any action of the state has been tried fewer than explore_visits times), then epsilon-greedy
with epsilon = max(epsilon_min, epsilon * epsilon_decay ** epoch).

An epoch is episodes_per_epoch episodes (played in `batch` worlds at once, each world starting its next
episode as soon as one ends). Per epoch the min / mean / max distance gained (ball, start of episode to its
end, towards the goal centre) is recorded. Stopping rule (the paper's): with moving averages over `window`
epochs of the epoch minima and maxima, training ends at the first epoch where the moving-average max has
not exceeded its best by more than max_tol for `window` epochs ("the max stopped rising") and the moving
average min is at least min_threshold ("the min is constantly above the threshold"), after at least
min_epochs; else after max_epochs (epochs_to_stop is then null).

The threshold. The paper's 20 m is out of reach in this scenario: the opponent is an interceptor that runs
faster (about 1.0 m/cycle) than a player dribbling (about 0.75 m/cycle with its kicks), and it starts as
close as opp_min = 8 m ahead, so in the hardest placements of an epoch the ball is lost after a few metres
whatever the dribbler does (moving averages of the epoch minimum stay at about 1-1.5 m with the untrained
policy and about 2-3 m after learning, while the mean gain doubles). min_threshold is therefore a Config
field, by default 2.5 m: the level the moving-average minimum reaches once the policy has learned.

Restarts. How well a run's table dribbles depends on its seed, which the stopping rule does not see: four
runs of the default config (seeds 0-3) stopped after 298, 289, 520 and 478 epochs, and on the same 1000
situations their tables gained 16.3, 17.0, 17.1 and 18.3 m an episode (standard errors about 0.4). So a
training makes `restarts` runs, run r seeded seed + r (`--seed S --restarts 1`, S = seed + r, makes run r's
table again), plays each run's greedy table on the same `validation_episodes` situations of a stream of their
own (neither a training's nor an evaluation's), and keeps the table that gains most there (the first of
equals). The metrics and the curve are the kept run's; `restarts` in the metrics lists every run. (Among
four opponents, always dribbling in the dribble-or-pass scenario, the same tables gained 9.9, 13.1, 12.1 and
13.0 m a possession: the choice is made on the paper's 1 v 1 task, which ranks them otherwise.)

`evaluate` plays the same situations (same placements, same simulator seed) with the learned policy, with
"always straight at the goal" (action 0 degrees) and with a random direction per decision, and reports the
distance gained per episode (min, mean, max) and the rate of episodes in which the ball was kept (goal area
reached or the cycle limit hit without loss or ball out).
"""
from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from il_msgs_py.contract import MAX_SEED
from il_sim.core.state import PLAY_MODE

from .. import nets
from ..skills import dribble as skill
from ..world_model import WorldModel
from .arena import Arena
from .common import (LOWER_DIR_HELP, Hyperparameters, config_json, evaluated_lower_dir, hp, learned_intercept,
                     lower_dir_problem, ordered, progress, rounded, seed_everything, writable_dir, write_metrics)

D, O = 0, 1                     # player indices: the dribbler (left 1), the opponent (right 1)
N_ACTIONS = len(skill.ACTIONS)
STRAIGHT = skill.ACTIONS.index(0.0)
VALIDATION_STREAM = 0x7A11D     # the validation situations: default_rng([seed, VALIDATION_STREAM])


@dataclass
class Config(Hyperparameters):
    """Q-TD training of the dribble skill against an intercepting opponent."""

    seed: int = hp(0, 'random seed (simulator, placements, exploration)', within='[0, inf)')
    out: Path = hp(nets.WEIGHTS_DIR, 'where dribble.npz / .metrics.json / .png are written')
    batch: int = hp(8, 'worlds played at once', within='[1, inf)')
    episodes_per_epoch: int = hp(8, 'episodes per epoch (min / mean / max distance gained are per epoch)',
                                 within='[1, inf)')
    max_epochs: int = hp(700, 'budget: epochs at most when the stopping rule does not fire', within='[1, inf)')
    min_epochs: int = hp(150, 'epochs before the stopping rule may fire', within='[0, inf)')
    window: int = hp(50, 'W: epochs of the moving averages and of "no new max" in the stopping rule', within='[1, inf)')
    min_threshold: float = hp(2.5, 'm: the moving-average epoch min distance gained must reach this (paper: 20, '
                                   'out of reach here: see the module docstring)')
    max_tol: float = hp(0.5, 'm: a moving-average max this much above its best counts as still rising',
                        within='[0, inf)')
    alpha: float = hp(0.1, 'learning rate floor: alpha_n = max(alpha, 1 / visits)', within='(0, 1]')
    gamma: float = hp(0.9, 'discount per decision', within='[0, 1]')
    epsilon: float = hp(0.3, 'epsilon-greedy exploration at epoch 0 (after the decision-based phase)', within='[0, 1]')
    epsilon_decay: float = hp(0.993, 'epsilon multiplied by this each epoch', within='(0, 1]')
    epsilon_min: float = hp(0.02, 'epsilon floor', within='[0, 1]')
    explore_visits: int = hp(3, 'decision-based exploration: the least-tried action while a state has one tried '
                             'fewer times than this', within='[0, inf)')
    time_cost: float = hp(0.1, 'm of reward lost per cycle', within='[0, inf)')
    loss_penalty: float = hp(30.0, 'reward lost when the ball is lost or goes out', within='[0, inf)')
    goal_bonus: float = hp(10.0, 'reward for reaching the penalty area with the ball', within='[0, inf)')
    max_cycles: int = hp(200, 'cycles per episode at most', within='[1, inf)')
    max_step_cycles: int = hp(20, 'cycles for a dribble step to get the ball back at the feet, else it is lost',
                              within='[1, inf)')
    x_min: float = hp(-35.0, 'dribbler start x range, team frame (own half .. midfield)', within='[-52.5, 52.5]')
    x_max: float = hp(0.0, 'dribbler start x range, upper end', within='[-52.5, 52.5]')
    y_max: float = hp(22.0, 'dribbler start |y| at most', within='[0, 34]')
    opp_min: float = hp(8.0, 'm: the opponent starts at least this far ahead', within='[0, inf)')
    opp_max: float = hp(20.0, 'm: the opponent starts at most this far ahead', within='[0, inf)')
    opp_spread: float = hp(40.0, 'degrees: the opponent starts within this of the goal direction', within='[0, 180]')
    restarts: int = hp(4, 'runs, run r seeded seed + r; the one whose table gains most on the validation '
                          'situations is kept', within='[1, inf)')
    validation_episodes: int = hp(200, 'situations each run is validated on (a stream of their own)',
                                  within='[1, inf)')
    eval_episodes: int = hp(200, 'situations of the evaluation run at the end of training', within='[0, inf)')
    lower_dir: str = hp('', "the opponent's intercept.npz: " + LOWER_DIR_HELP)

    def relations(self) -> list[str | None]:
        run_seeds = None if self.seed + self.restarts - 1 <= MAX_SEED else (
            f'seed + restarts - 1 must be at most {MAX_SEED} (run r is seeded seed + r), got {self.seed} + '
            f'{self.restarts} - 1')
        return [ordered(self, 'x_min', 'x_max'), ordered(self, 'opp_min', 'opp_max'), lower_dir_problem(self),
                run_seeds]


# ---------------------------------------------------------------------------------------------------------
# the opponent

# ---------------------------------------------------------------------------------------------------------
# situations and episodes

def sample_situation(rng: np.random.Generator, cfg: Config) -> tuple[float, ...]:
    """(x, y, body) of the dribbler and of the opponent, team frame of the dribbler (= global)."""
    x, y = rng.uniform(cfg.x_min, cfg.x_max), rng.uniform(-cfg.y_max, cfg.y_max)
    g = math.degrees(math.atan2(-y, 52.5 - x))
    body = g + rng.uniform(-20.0, 20.0)
    d = rng.uniform(cfg.opp_min, cfg.opp_max)
    a = math.radians(g + rng.uniform(-cfg.opp_spread, cfg.opp_spread))
    ox = float(np.clip(x + d * math.cos(a), -51.0, 51.0))
    oy = float(np.clip(y + d * math.sin(a), -33.0, 33.0))
    obody = math.degrees(math.atan2(y - oy, x - ox)) + rng.uniform(-20.0, 20.0)
    return x, y, body, ox, oy, obody


def goal_distance(x: float, y: float) -> float:
    return math.hypot(52.5 - x, y)


def in_goal_area(x: float, y: float, params) -> bool:
    f = params.field
    return x >= f.pitch_length / 2 - f.penalty_area_length and abs(y) <= f.penalty_area_width / 2


class _Episode:
    __slots__ = ('start', 'cycles', 'warm', 's', 'a', 'step_from', 'step_cycles')

    def __init__(self, start: float):
        self.start, self.cycles, self.warm = start, 0, True
        self.s = self.a = None
        self.step_from, self.step_cycles = start, 0


class Dribbling:
    """B worlds of dribbler v opponent; `cycle()` advances all one cycle and returns the episodes that
    ended: (world, gain, outcome). `choose(b, s, wm)` picks the action at a decision; `learn` (if set) is
    called with (s, a, r, s', terminal) for every finished step."""

    def __init__(self, batch: int, seed: int, cfg: Config, opponent, choose, learn=None):
        self.arena = Arena(batch, 1, 1, seed=seed)
        self.params = self.arena.params
        self.cfg, self.choose, self.learn = cfg, choose, learn
        # one skill object per world: a skill may keep per-player state between cycles
        self.opponents = [copy.copy(opponent) for _ in range(batch)]
        self.episodes: list[_Episode | None] = [None] * batch
        self.arena.sim.set_play_mode('play_on')

    def reset(self, b: int, situation) -> None:
        x, y, body, ox, oy, obody = situation
        sim, w = self.arena.sim, self.arena.sim.world
        sim.place_player(0, 1, x, y, body, worlds=[b])
        sim.place_player(1, 1, ox, oy, obody, worlds=[b])
        r = math.radians(body)
        sim.place_ball(x + 0.6 * math.cos(r), y + 0.6 * math.sin(r), worlds=[b])
        p = self.params
        w.stamina[b], w.effort[b], w.recovery[b], w.capacity[b] = p.stamina_max, 1.0, 1.0, p.stamina_capacity
        w.cycle[b], w.half[b] = 0, 1
        sim.set_play_mode('play_on', worlds=[b])
        a = self.arena
        a.models[b] = [WorldModel(s, u, self.params) for s, u in zip(a.sides, a.unums)]
        a.last[b] = [None] * a.n_players
        self.opponents[b] = copy.copy(self.opponents[b])
        bx, by = (float(v) for v in w.ball_pos[b])
        self.episodes[b] = _Episode(goal_distance(bx, by))

    def active(self) -> list[int]:
        return [b for b, e in enumerate(self.episodes) if e is not None]

    def _terminal(self, b: int, ep: _Episode):
        """(outcome, terminal reward) of world b now, from the truth; None while the episode goes on."""
        w, p, cfg = self.arena.sim.world, self.params, self.cfg
        bx, by = (float(v) for v in w.ball_pos[b])
        ox, oy = (float(v) for v in w.pos[b, O])
        if math.hypot(ox - bx, oy - by) <= p.kickable_distance:
            return 'lost', -cfg.loss_penalty
        if int(w.play_mode[b]) != PLAY_MODE['play_on']:
            return 'out', -cfg.loss_penalty
        if in_goal_area(bx, by, p):
            return 'goal', cfg.goal_bonus
        if ep.step_cycles > cfg.max_step_cycles:
            return 'lost', -cfg.loss_penalty
        if ep.cycles >= cfg.max_cycles:
            return 'time', 0.0
        return None

    def cycle(self) -> list[tuple[int, float, str]]:
        a, w, cfg = self.arena, self.arena.sim.world, self.cfg
        worlds = self.active()
        if not worlds:
            return []
        a.observe([D, O], worlds)
        cmds, ended = {}, []
        for b in worlds:
            ep = self.episodes[b]
            bx, by = (float(v) for v in w.ball_pos[b])
            dist = goal_distance(bx, by)
            wd, wo = a.models[b][D], a.models[b][O]
            if ep.warm:
                ready = wd.me.conf > 0 and wd.ball is not None and wo.ball is not None
                if not ready and ep.cycles < 4:
                    ep.cycles += 1
                    continue
                ep.warm = False
                ep.cycles = 0
            end = self._terminal(b, ep)
            if end is not None:
                outcome, bonus = end
                if ep.s is not None and self.learn is not None:
                    self.learn(ep.s, ep.a, ep.step_from - dist - cfg.time_cost * ep.step_cycles + bonus, None, True)
                ended.append((b, ep.start - dist, outcome))
                self.episodes[b] = None
                continue
            if wd.ball is not None and skill.controlled(wd):
                s = skill.state(wd)
                if ep.s is not None and self.learn is not None:
                    self.learn(ep.s, ep.a, ep.step_from - dist - cfg.time_cost * ep.step_cycles, s, False)
                act = self.choose(b, s, wd)
                ep.s, ep.a, ep.step_from, ep.step_cycles = s, act, dist, 0
                cmds[(b, D)] = skill.kick(wd, act)
            elif wd.ball is not None:
                cmds[(b, D)] = skill.chase(wd)
            cmds[(b, O)] = self.opponents[b].act(wo, {})
            ep.cycles += 1
            ep.step_cycles += 1
        a.step(cmds)
        return ended


# ---------------------------------------------------------------------------------------------------------
# Q-TD

class Learner:
    def __init__(self, cfg: Config, rng: np.random.Generator):
        self.cfg, self.rng = cfg, rng
        self.q = np.zeros((skill.N_STATES, N_ACTIONS), np.float64)
        self.visits = np.zeros((skill.N_STATES, N_ACTIONS), np.int64)
        self.epsilon = cfg.epsilon
        self.updates = 0

    def choose(self, b: int, s: int, wm) -> int:
        v = self.visits[s]
        if v.min() < self.cfg.explore_visits:
            least = np.flatnonzero(v == v.min())
            a = int(least[self.rng.integers(len(least))])
        elif self.rng.random() < self.epsilon:
            a = int(self.rng.integers(N_ACTIONS))
        else:
            best = np.flatnonzero(self.q[s] == self.q[s].max())
            a = int(best[self.rng.integers(len(best))])
        self.visits[s, a] += 1
        return a

    def learn(self, s: int, a: int, r: float, s2: int | None, terminal: bool) -> None:
        target = r if terminal else r + self.cfg.gamma * self.q[s2].max()
        alpha = max(self.cfg.alpha, 1.0 / max(self.visits[s, a], 1))
        self.q[s, a] += alpha * (target - self.q[s, a])
        self.updates += 1


def stopping_epoch(mins: list[float], maxs: list[float], cfg: Config) -> int | None:
    """The first epoch (1-based) at which the stopping rule holds, None if it never does."""
    W = cfg.window
    best, since_best = -math.inf, 0
    for e in range(W, len(maxs) + 1):
        ma_max = float(np.mean(maxs[e - W:e]))
        ma_min = float(np.mean(mins[e - W:e]))
        if ma_max > best + cfg.max_tol:
            best, since_best = ma_max, 0
        else:
            since_best += 1
        if e >= cfg.min_epochs and since_best >= W and ma_min >= cfg.min_threshold:
            return e
    return None


@dataclass
class Run:
    """One run of the training: its Q-table, its per-epoch curves and where the stopping rule fired."""

    seed: int
    learner: Learner
    mins: list[float]
    means: list[float]
    maxs: list[float]
    kept: list[float]
    stop: int | None
    cycles: int
    table: nets.QTable | None = None        # the Q-table as saved, and its validation: set by train()
    validation: dict | None = None


def train_run(cfg: Config, seed: int, opponent, label: str) -> Run:
    """One run of Q-TD seeded `seed`, until the stopping rule or max_epochs."""
    rng = seed_everything(seed)
    learner = Learner(cfg, rng)
    game = Dribbling(cfg.batch, seed, cfg, opponent, learner.choose, learner.learn)
    situations = np.random.default_rng(seed + 1)
    for b in range(cfg.batch):
        game.reset(b, sample_situation(situations, cfg))
    mins, means, maxs, kept = [], [], [], []
    gains, outcomes = [], []
    stop = None
    bar = progress(cfg.max_epochs, label)
    cycles = 0
    while len(mins) < cfg.max_epochs and stop is None:
        for b, gain, outcome in game.cycle():
            gains.append(gain)
            outcomes.append(outcome)
            game.reset(b, sample_situation(situations, cfg))
            if len(gains) == cfg.episodes_per_epoch:
                mins.append(min(gains))
                means.append(float(np.mean(gains)))
                maxs.append(max(gains))
                kept.append(sum(o in ('goal', 'time') for o in outcomes) / len(outcomes))
                gains, outcomes = [], []
                learner.epsilon = max(cfg.epsilon_min, cfg.epsilon * cfg.epsilon_decay ** len(mins))
                bar.set_postfix(min=f'{mins[-1]:.1f}', mean=f'{means[-1]:.1f}', max=f'{maxs[-1]:.1f}')
                bar.update(1)
                stop = stopping_epoch(mins, maxs, cfg) if len(mins) >= cfg.min_epochs else None
                if stop is not None or len(mins) >= cfg.max_epochs:
                    break
        cycles += 1
    bar.close()
    return Run(seed, learner, mins, means, maxs, kept, stop, cycles)


def validation_situations(cfg: Config) -> list[tuple[float, ...]]:
    rng = np.random.default_rng([cfg.seed, VALIDATION_STREAM])
    return [sample_situation(rng, cfg) for _ in range(cfg.validation_episodes)]


def train(cfg: Config) -> dict:
    writable_dir(cfg.out)
    t0 = time.time()
    opponent, opponent_desc = learned_intercept(cfg.lower_dir)
    validation = validation_situations(cfg)
    runs = []
    for r in range(cfg.restarts):
        run = train_run(cfg, cfg.seed + r, opponent, f'dribble Q-TD epochs (run {r + 1} of {cfg.restarts})')
        # validated as it would be saved and played (float32: ties fall as they will there)
        table = run.table = nets.QTable(q=run.learner.q.astype(np.float32), visits=run.learner.visits, meta=dict(
            skill.META, name='dribble', trainer='il_skills.training.dribble', config=config_json(cfg),
            opponent=opponent_desc, command='il train dribble', run_seed=run.seed))
        run.validation = _summary(*play(validation, lambda b, s, wm, table=table: table.best(s), cfg.seed,
                                        cfg, opponent))
        print(f"dribble run {r + 1} of {cfg.restarts} (seed {run.seed}): {len(run.mins)} epochs, validation "
              f"{run.validation['mean']:.2f} m an episode", flush=True)
        runs.append(run)
    best = max(range(len(runs)), key=lambda r: runs[r].validation['mean'])     # the first of equals
    run = runs[best]
    learner, mins, means, maxs, kept, stop = run.learner, run.mins, run.means, run.maxs, run.kept, run.stop
    train_s = time.time() - t0
    out = Path(cfg.out)
    run.table.save(out / 'dribble.npz')
    plot(out / 'dribble.png', mins, means, maxs, stop, cfg, f'run {best + 1} of {cfg.restarts}, seed {run.seed}')
    metrics = {
        'skill': 'dribble', 'method': 'tabular Q-learning (Q-TD)', 'config': config_json(cfg),
        'opponent': opponent_desc,
        'kept_run': {'run': best + 1, 'seed': run.seed},
        'restarts': [{'run': r + 1, 'seed': x.seed, 'epochs': len(x.mins), 'epochs_to_stop': x.stop,
                      'validation': x.validation} for r, x in enumerate(runs)],
        'validation_episodes': cfg.validation_episodes,
        'epochs': len(mins), 'epochs_to_stop': stop, 'episodes': len(mins) * cfg.episodes_per_epoch,
        'q_updates': learner.updates, 'simulated_cycles': run.cycles * cfg.batch,
        'qtable': {'states': skill.N_STATES, 'actions': N_ACTIONS,
                   'states_visited': int((learner.visits.sum(1) > 0).sum()),
                   'state_actions_visited': int((learner.visits > 0).sum())},
        'per_epoch': {'min': rounded(mins, 3), 'mean': rounded(means, 3), 'max': rounded(maxs, 3),
                      'kept_rate': rounded(kept, 3)},
        'paper': {'epochs_to_stop': 400, 'min_threshold_m': 20},
        'train_seconds': round(train_s, 1),
    }
    write_metrics(out / 'dribble.metrics.json', metrics)
    if cfg.eval_episodes:
        metrics['evaluation'] = evaluate(cfg.seed + 1000, cfg.eval_episodes, out, lower_dir=cfg.lower_dir)
        write_metrics(out / 'dribble.metrics.json', metrics)
    return metrics


def plot(path: Path, mins, means, maxs, stop: int | None, cfg: Config, run: str) -> None:
    """The paper's Figure 2 for the kept run: distance gained per epoch (min, mean, max; thin: per epoch, thick:
    moving averages over `window` epochs, the quantities of the stopping rule), the threshold and the stop."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    path.parent.mkdir(parents=True, exist_ok=True)
    epochs = np.arange(1, len(mins) + 1)
    fig, ax = plt.subplots(figsize=(7.5, 4.4), dpi=110)
    for label, ys, color in (('max', maxs, 'tab:green'), ('mean', means, 'tab:orange'), ('min', mins, 'tab:blue')):
        ys = np.asarray(ys, float)
        ax.plot(epochs, ys, lw=0.6, alpha=0.35, color=color)
        if len(ys) >= cfg.window:
            ma = np.convolve(ys, np.ones(cfg.window) / cfg.window, mode='valid')
            ax.plot(epochs[cfg.window - 1:], ma, lw=2, color=color, label=f'{label} ({cfg.window}-epoch average)')
        else:
            ax.plot(epochs, ys, lw=1.5, color=color, label=label)
    ax.axhline(cfg.min_threshold, ls='--', lw=1, color='grey')
    ax.annotate(f'min threshold {cfg.min_threshold:g} m (paper: 20)', (1, cfg.min_threshold), fontsize=8,
                va='bottom', color='grey')
    if stop is not None:
        ax.axvline(stop, ls=':', color='k')
        ax.annotate(f'stopping rule: epoch {stop} (paper: ~400)', (stop, ax.get_ylim()[1]), fontsize=8,
                    ha='right', va='top')
    ax.set_title(f"Dribble Q-TD: distance gained per epoch, {run} (cf. the paper's Figure 2)", fontsize=10)
    ax.set_xlabel(f'epoch ({cfg.episodes_per_epoch} episodes)')
    ax.set_ylabel('distance gained towards the goal (m)')
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc='upper left')
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


# ---------------------------------------------------------------------------------------------------------
# evaluation

def play(situations, choose, seed: int, cfg: Config, opponent) -> tuple[list[float], list[str]]:
    """Each situation played once (one world each, all at once) with the given decision rule."""
    game = Dribbling(len(situations), seed, cfg, opponent, choose)
    for b, sit in enumerate(situations):
        game.reset(b, sit)
    gains, outcomes = [0.0] * len(situations), [''] * len(situations)
    while game.active():
        for b, gain, outcome in game.cycle():
            gains[b], outcomes[b] = gain, outcome
    return gains, outcomes


def _summary(gains, outcomes) -> dict:
    kept = sum(o in ('goal', 'time') for o in outcomes)
    return {'min': round(float(np.min(gains)), 3), 'mean': round(float(np.mean(gains)), 3),
            'max': round(float(np.max(gains)), 3), 'kept_rate': round(kept / len(gains), 4),
            'outcomes': {k: outcomes.count(k) for k in ('goal', 'time', 'lost', 'out')}}


def evaluate(seed: int, episodes: int | None = None, weights_dir: Path | None = None, lower_dir=None) -> dict:
    """The learned dribble vs always straight at the goal vs a random direction per decision, on the same
    situations (placements and simulator seed): distance gained per episode and ball-kept rate; plus the
    epochs to the stopping rule from the shipped metrics. The opponent runs lower_dir's intercept weights
    (default: weights_dir's) when there are some, else the shipped ones."""
    lower_dir = evaluated_lower_dir(weights_dir, lower_dir)
    weights_dir = Path(weights_dir or nets.WEIGHTS_DIR)
    learned = skill.Dribble.load(weights_dir)
    cfg_meta = learned.table.meta.get('config', {})
    cfg = Config(**{k: v for k, v in cfg_meta.items() if k in Config.__dataclass_fields__
                    and k not in ('out', 'lower_dir')})
    # the table's own setting, or (for one trained with --eval-episodes 0) the default
    episodes = episodes or cfg.eval_episodes or Config.eval_episodes
    opponent, opponent_desc = learned_intercept(lower_dir)
    rng = np.random.default_rng(seed)
    situations = [sample_situation(rng, cfg) for _ in range(episodes)]
    rand = np.random.default_rng(seed + 1)
    result = {}
    for name, choose in (('learned', lambda b, s, wm: learned.table.best(s)),
                         ('straight', lambda b, s, wm: STRAIGHT),
                         ('random', lambda b, s, wm: int(rand.integers(N_ACTIONS)))):
        result[name] = _summary(*play(situations, choose, seed, cfg, opponent))
    metrics_path = weights_dir / 'dribble.metrics.json'
    stop = None
    if metrics_path.is_file():
        import json
        try:
            stop = json.loads(metrics_path.read_text()).get('epochs_to_stop')
        except ValueError:
            stop = None
    result['epochs_to_stop'] = stop
    result['episodes'] = episodes
    result['opponent'] = opponent_desc
    return result
