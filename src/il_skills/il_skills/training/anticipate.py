"""Training and evaluation of the anticipate-a-pass skill: tabular Q-learning (Q-TD) over the viewcone.

Scenario (one episode, team frame of the learner = global; our team attacks +x): on the opponents' half
(0 <= x <= 50, |y| <= 32) stand four teammates of the learner and five opponents, at random (at least
min_gap m apart). One teammate (left 2) is the passer: it holds the ball at its feet (x in [0, 25]), standing
still, its body facing roughly the learner's area (the direction to the learner's start, +- passer_spread
degrees, so that the learner sometimes starts outside its cone). The learner (left 3) starts passer_min ..
passer_max m from the passer, facing it. The other seven players drift slowly: each dashes with drift_power
every cycle along a random heading of its own (about drift_power / 100 m per cycle; 0 keeps them still).

The learner acts through its own world model only: every `step_cycles` cycles it takes a decision, the
state being skills.anticipate.situation (the viewcone built from its beliefs, in the canonical side), the
action one of the four of skills.anticipate, carried out (skills.anticipate.world_action) with
skills.anticipate.command for step_cycles cycles. The reward is the
viewcone's (viewcone.reward) of the state reached, computed from the ground truth (true positions and the
passer's true body direction): what the passer would really see. Q(s, a) += alpha_n (r + gamma max Q(s') -
Q(s, a)), alpha_n = max(alpha, 1 / n(s, a)), epsilon-greedy with epsilon decaying linearly from epsilon to
epsilon_min over the iterations. The scenario is left-right symmetric, so each transition from a state
inside the cone is also learned as seen in a mirror (mirrored_transition; `mirror`); from outside the cone
the states are already read on one side (skills.anticipate.situation), where the mirror image's transition
is the same one. One iteration = one
decision and its Q update; an episode is warmup_cycles of looking around (the skill's neck scan, no
decisions: the model gets to know the players about, as it would have in a match) and then
steps_per_episode decisions; then the world is placed anew. Default 60,000 iterations (the paper: over
28,000).

Evaluation (`evaluate`): "appropriate direction". A decision taken in a situation s is appropriate when
the true reward (viewcone.reward of the ground-truth viewcone) of the situation it leads to, step_cycles
cycles later, is strictly higher than that of s: reward(s') > reward(s) + 1e-9. (Where s is already at
R_MAX nothing is appropriate by this count, for either policy; a secondary count, "keep_max", also counts
keeping R_MAX there.) Situations: `episodes` fresh placements of the
training scenario (its own seed); in each, after a warm-up, eval_steps decisions in a row; at each one the
situation is forked (a deep copy of the worlds, world models and random streams): one copy takes the
learned policy's action, one a uniformly random action (the baseline), and the walk goes on from the
random copy (so that the situations are the scenario's, not the learned policy's favourites). Reported:
appropriate / total / rate (with a 95% Wilson interval) for both, and improvement = learned_rate /
random_rate - 1 (the paper: about 0.7, "approximately 70% more often"); the same under "keep_max".
"""
from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from il_msgs_py.messages import Command, Dash

from .. import nets, viewcone
from ..skills import anticipate as skill
from ..world_model import WorldModel
from .arena import Arena
from .common import (Hyperparameters, config_json, hp, ordered, plot_curves, progress, rounded, seed_everything,
                     wilson, writable_dir, write_metrics)

N_LEFT = N_RIGHT = 5
PASSER, LEARNER = 1, 2          # player indices: left 2 holds the ball, left 3 learns
PASSER_UNUM = 2
N_ACTIONS = len(skill.ACTIONS)


@dataclass
class Config(Hyperparameters):
    """Q-TD training of anticipating a pass (the viewcone) in a 5 v 5 on one half."""

    seed: int = hp(0, 'random seed (simulator, placements, exploration)', within='[0, inf)')
    out: Path = hp(nets.WEIGHTS_DIR, 'where anticipate.npz / .metrics.json / .png are written')
    iterations: int = hp(60000, 'learning iterations (decisions with a Q update); the paper: over 28000',
                         within='[1, inf)')
    batch: int = hp(16, 'worlds played at once', within='[1, inf)')
    steps_per_episode: int = hp(20, 'decisions per episode before the world is placed anew', within='[1, inf)')
    step_cycles: int = hp(5, 'cycles one decision lasts', within='[1, inf)')
    alpha: float = hp(0.02, 'learning rate floor: alpha_n = max(alpha, 1 / visits)', within='(0, 1]')
    gamma: float = hp(0.8, 'discount per decision', within='[0, 1]')
    epsilon: float = hp(0.4, 'epsilon-greedy exploration at the start (decays linearly)', within='[0, 1]')
    epsilon_min: float = hp(0.05, 'epsilon at the end', within='[0, 1]')
    drift_power: float = hp(5.0, 'dash power of the drifting players (about power / 100 m per cycle)',
                            within='[0, 100]')
    passer_spread: float = hp(60.0, 'degrees: the passer faces the learner\'s start +- this', within='[0, 180]')
    passer_min: float = hp(8.0, 'm: the learner starts at least this far from the passer', within='[0, inf)')
    passer_max: float = hp(30.0, 'm: and at most this far', within='[0, inf)')
    min_gap: float = hp(1.5, 'm: players start at least this far apart', within='[0, inf)')
    warmup_cycles: int = hp(12, 'cycles the learner looks around (stay) before its first decision of an episode',
                            within='[0, inf)')
    eval_episodes: int = hp(500, 'evaluation situations (placements) at the end of training', within='[0, inf)')
    eval_steps: int = hp(4, 'decisions per evaluation placement', within='[1, inf)')
    curve_every: int = hp(1000, 'iterations per point of the learning curve', within='[1, inf)')
    mirror: bool = hp(True, 'also learn from each transition seen in a mirror (the scenario is left-right symmetric)')

    def relations(self) -> list[str | None]:
        return [ordered(self, 'passer_min', 'passer_max')]


# ---------------------------------------------------------------------------------------------------------
# the scenario

def sample_situation(rng: np.random.Generator, cfg: Config) -> dict:
    """Global (= the learner's team frame) positions and bodies of all ten players."""
    def free(x0, x1, y0, y1, taken, ok=lambda x, y: True):
        for _ in range(1000):
            x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
            if ok(x, y) and all(math.hypot(x - a, y - b) >= cfg.min_gap for a, b in taken):
                return x, y
        return x, y

    taken = []
    px, py = free(0.0, 25.0, -25.0, 25.0, taken)
    taken.append((px, py))
    lx, ly = free(0.0, 50.0, -32.0, 32.0, taken,
                  lambda x, y: cfg.passer_min <= math.hypot(x - px, y - py) <= cfg.passer_max)
    taken.append((lx, ly))
    others = []
    for _ in range(N_LEFT + N_RIGHT - 2):
        x, y = free(0.0, 50.0, -32.0, 32.0, taken)
        taken.append((x, y))
        others.append((x, y, rng.uniform(-180.0, 180.0)))
    pbody = math.degrees(math.atan2(ly - py, lx - px)) + rng.uniform(-cfg.passer_spread, cfg.passer_spread)
    lbody = math.degrees(math.atan2(py - ly, px - lx))
    return {'passer': (px, py, pbody), 'learner': (lx, ly, lbody), 'others': others}


def _other_indices() -> list[int]:
    return [p for p in range(N_LEFT + N_RIGHT) if p not in (PASSER, LEARNER)]


def truth_cone(arena: Arena, b: int) -> viewcone.Viewcone:
    """The viewcone as the passer truly sees it (ground truth, for rewards and evaluation)."""
    w = arena.sim.world
    pos = w.pos[b]
    mates = [tuple(map(float, pos[p])) for p in range(N_LEFT) if p not in (PASSER, LEARNER)]
    opps = [tuple(map(float, pos[p])) for p in range(N_LEFT, N_LEFT + N_RIGHT)]
    return viewcone.viewcone(tuple(map(float, pos[PASSER])), float(w.body[b, PASSER]),
                             tuple(map(float, pos[LEARNER])), mates, opps)


class Anticipating:
    """B worlds of the scenario; per world an episode that `reset` places. Decisions are taken by the
    caller through `decide_all(choose)`; `run_step(actions)` carries them out for step_cycles cycles."""

    def __init__(self, batch: int, seed: int, cfg: Config):
        self.cfg = cfg
        self.arena = Arena(batch, N_LEFT, N_RIGHT, seed=seed)
        self.params = self.arena.params
        self.arena.sim.set_play_mode('play_on')
        self.steps = [0] * batch
        self.mirrored = [False] * batch     # per world: the last state read is the mirror image's

    def reset(self, b: int, sit: dict) -> None:
        sim, w, p = self.arena.sim, self.arena.sim.world, self.params
        px, py, pbody = sit['passer']
        sim.place_player(0, PASSER + 1, px, py, pbody, worlds=[b])
        lx, ly, lbody = sit['learner']
        sim.place_player(0, LEARNER + 1, lx, ly, lbody, worlds=[b])
        for q, (x, y, body) in zip(_other_indices(), sit['others']):
            side, unum = (0, q + 1) if q < N_LEFT else (1, q - N_LEFT + 1)
            sim.place_player(side, unum, x, y, body, worlds=[b])
        r = math.radians(pbody)
        sim.place_ball(px + 0.6 * math.cos(r), py + 0.6 * math.sin(r), worlds=[b])
        w.stamina[b], w.effort[b], w.recovery[b], w.capacity[b] = p.stamina_max, 1.0, 1.0, p.stamina_capacity
        w.cycle[b], w.half[b] = 0, 1
        sim.set_play_mode('play_on', worlds=[b])
        a = self.arena
        a.models[b] = [WorldModel(s, u, p) for s, u in zip(a.sides, a.unums)]
        a.last[b] = [None] * a.n_players
        self.steps[b] = 0

    def _drift_commands(self, worlds) -> dict:
        if self.cfg.drift_power <= 0:
            return {}
        cmd = Command(cycle=0, body=Dash(self.cfg.drift_power))
        return {(b, q): cmd for b in worlds for q in _other_indices()}

    def warm_up(self, worlds) -> None:
        """warmup_cycles cycles of 'stay' (facing the passer, the neck scanning around) without decisions, so
        that the learner's model has seen the passer and the players about, as it would in a match."""
        a = self.arena
        for _ in range(self.cfg.warmup_cycles):
            a.observe([LEARNER], worlds)
            cmds = self._drift_commands(worlds)
            for b in worlds:
                wm = a.models[b][LEARNER]
                p = skill.find_passer(wm, PASSER_UNUM)
                cmds[(b, LEARNER)] = skill.command(wm, 0, p) if p is not None else Command(cycle=wm.cycle)
            a.step(cmds)
        a.observe([LEARNER], worlds)

    def states(self, worlds) -> dict[int, int | None]:
        """The learner's state in each world, from its world model (None: no passer known); run_step carries
        out the actions chosen on them."""
        out = {}
        for b in worlds:
            wm = self.arena.models[b][LEARNER]
            p = skill.find_passer(wm, PASSER_UNUM)
            out[b], self.mirrored[b] = skill.situation(wm, p) if p is not None else (None, False)
        return out

    def run_step(self, actions: dict[int, int]) -> None:
        """Carry out each world's action for step_cycles cycles (the learner re-reads its model every
        cycle); the model is up to date with the last cycle afterwards."""
        a = self.arena
        worlds = list(actions)
        actions = {b: skill.world_action(act, self.mirrored[b]) for b, act in actions.items()}
        for t in range(self.cfg.step_cycles):
            if t > 0:
                a.observe([LEARNER], worlds)
            cmds = self._drift_commands(worlds)
            for b, act in actions.items():
                wm = a.models[b][LEARNER]
                p = skill.find_passer(wm, PASSER_UNUM)
                cmds[(b, LEARNER)] = skill.command(wm, act, p) if p is not None else Command(cycle=wm.cycle)
            a.step(cmds)
        a.observe([LEARNER], worlds)
        for b in worlds:
            self.steps[b] += 1


# ---------------------------------------------------------------------------------------------------------
# Q-TD

def mirrored_transition(s: int, a: int, s2: int | None) -> tuple[int, int, int | None]:
    """(s, a, s2) of a transition from inside the cone as seen in a mirror, in the canonical side of
    skills.anticipate.situation: arcs reversed and right and left swapped, but a next state outside the cone
    stays as it is (the mirror image of a learner outside on the right is outside on the left, which is read
    on the right again)."""
    if s2 is not None and viewcone.decode(s2)[1] != viewcone.OUTSIDE:
        s2 = viewcone.mirror(s2)
    return viewcone.mirror(s), skill.MIRROR_ACTION[a], s2


def update(q: np.ndarray, visits: np.ndarray, s: int, a: int, s2: int | None, r: float, cfg: Config) -> None:
    """One Q-TD update: Q(s, a) += alpha_n (r + gamma max Q(s') - Q(s, a)); s2 None: no bootstrap."""
    visits[s, a] += 1
    boot = 0.0 if s2 is None else cfg.gamma * q[s2].max()
    alpha = max(cfg.alpha, 1.0 / visits[s, a])
    q[s, a] += alpha * (r + boot - q[s, a])


def train(cfg: Config) -> dict:
    writable_dir(cfg.out)
    rng = seed_everything(cfg.seed)
    t0 = time.time()
    q = np.zeros((viewcone.N_STATES, N_ACTIONS), np.float64)
    visits = np.zeros((viewcone.N_STATES, N_ACTIONS), np.int64)
    game = Anticipating(cfg.batch, cfg.seed, cfg)
    placements = np.random.default_rng(cfg.seed + 1)
    worlds = list(range(cfg.batch))
    for b in worlds:
        game.reset(b, sample_situation(placements, cfg))
    game.warm_up(worlds)
    it = 0
    curve_it, curve_r, curve_unobstructed, curve_eps = [], [], [], []
    rewards, unob = [], []
    bar = progress(cfg.iterations, 'anticipate Q-TD iterations')
    s = game.states(worlds)
    while it < cfg.iterations:
        eps = cfg.epsilon + (cfg.epsilon_min - cfg.epsilon) * min(1.0, it / max(cfg.iterations, 1))
        actions = {}
        for b in worlds:
            st = s[b]
            if st is None:
                actions[b] = 0
            elif rng.random() < eps:
                actions[b] = int(rng.integers(N_ACTIONS))
            else:
                best = np.flatnonzero(q[st] == q[st].max())
                actions[b] = int(best[rng.integers(len(best))])
        game.run_step(actions)
        s2 = game.states(worlds)
        for b in worlds:
            vc = truth_cone(game.arena, b)
            r = viewcone.reward(vc)
            rewards.append(r)
            unob.append(vc.unobstructed)
            st, a = s[b], actions[b]
            if st is None:
                continue
            update(q, visits, st, a, s2[b], r=r, cfg=cfg)
            if cfg.mirror and viewcone.decode(st)[1] != viewcone.OUTSIDE:
                update(q, visits, *mirrored_transition(st, a, s2[b]), r=r, cfg=cfg)
            it += 1
            bar.update(1)
            if it % cfg.curve_every == 0:
                curve_it.append(it)
                curve_r.append(float(np.mean(rewards)))
                curve_unobstructed.append(float(np.mean(unob)))
                curve_eps.append(eps)
                bar.set_postfix(reward=f'{curve_r[-1]:.3f}', open=f'{curve_unobstructed[-1]:.2f}')
                rewards, unob = [], []
        done = [b for b in worlds if game.steps[b] >= cfg.steps_per_episode]
        for b in done:
            game.reset(b, sample_situation(placements, cfg))
        if done:
            game.warm_up(done)
            s2.update(game.states(done))
        s = s2
    bar.close()
    train_s = time.time() - t0
    table = nets.QTable(q=q.astype(np.float32), visits=visits, meta=dict(
        skill.META, name='anticipate', trainer='il_skills.training.anticipate', config=config_json(cfg),
        command='il train anticipate'))
    out = Path(cfg.out)
    table.save(out / 'anticipate.npz')
    plot_curves(out / 'anticipate.png', 'Anticipate a pass, Q-TD: mean true reward per decision',
                {'mean reward (per %d iterations)' % cfg.curve_every: (curve_it, curve_r),
                 'passer sees the learner unobstructed (rate)': (curve_it, curve_unobstructed)},
                'iteration', 'reward / rate', reference={'R_MAX (0, +1, 0)': viewcone.R_MAX})
    metrics = {
        'skill': 'anticipate', 'method': 'tabular Q-learning (Q-TD) over the viewcone', 'config': config_json(cfg),
        'iterations': it, 'qtable': {'states': viewcone.N_STATES, 'actions': N_ACTIONS,
                                     'states_visited': int((visits.sum(1) > 0).sum()),
                                     'state_actions_visited': int((visits > 0).sum())},
        'curve': {'iteration': curve_it, 'mean_reward': rounded(curve_r),
                  'unobstructed_rate': rounded(curve_unobstructed), 'epsilon': rounded(curve_eps)},
        'paper': {'iterations': 28000, 'states': 5103, 'improvement_over_random': 0.7},
        'train_seconds': round(train_s, 1),
    }
    write_metrics(out / 'anticipate.metrics.json', metrics)
    if cfg.eval_episodes:
        metrics['evaluation'] = evaluate(cfg.seed + 1000, cfg.eval_episodes, out)
        write_metrics(out / 'anticipate.metrics.json', metrics)
    return metrics


# ---------------------------------------------------------------------------------------------------------
# evaluation

def appropriate(r0: float, r1: float, keep_max: bool = False) -> bool:
    """Whether a decision was appropriate: the true reward after it, r1, is higher than before it, r0
    (r1 > r0 + 1e-9). keep_max (the secondary count): at R_MAX, where nothing is higher, keeping R_MAX
    counts too."""
    if keep_max and r0 >= viewcone.R_MAX - 1e-9:
        return r1 >= viewcone.R_MAX - 1e-9
    return r1 > r0 + 1e-9


def _fork(game: Anticipating) -> Anticipating:
    return copy.deepcopy(game)


def compare(game: Anticipating, worlds: list[int], policies: dict, steps: int) -> dict:
    """From the current situations of `worlds`, `steps` times: fork once per policy, one decision each;
    returns per policy [appropriate, appropriate with keep_max, total]. The walk goes on from the fork of
    the policy named 'random'."""
    counts = {name: [0, 0, 0] for name in policies}
    for _ in range(steps):
        r0 = {b: viewcone.reward(truth_cone(game.arena, b)) for b in worlds}
        s = game.states(worlds)
        nxt = game
        for name, policy in policies.items():
            g = _fork(game)
            g.run_step({b: policy(s[b]) for b in worlds})
            for b in worlds:
                r1 = viewcone.reward(truth_cone(g.arena, b))
                counts[name][0] += appropriate(r0[b], r1)
                counts[name][1] += appropriate(r0[b], r1, keep_max=True)
                counts[name][2] += 1
            if name == 'random':
                nxt = g
        game = nxt
    return counts


def _rates(counts: dict, k: int) -> dict:
    out = {}
    for name, c in counts.items():
        a, t = c[k], c[2]
        lo, hi = wilson(a, t)
        out[name] = {'appropriate': a, 'total': t, 'rate': round(a / max(t, 1), 4),
                     'rate_95ci': [round(lo, 4), round(hi, 4)]}
    rr = out['random']['rate']
    out['improvement'] = round(out['learned']['rate'] / rr - 1.0, 4) if rr > 0 else None
    return out


def evaluate(seed: int, episodes: int | None = None, weights_dir: Path | None = None) -> dict:
    """How often the learned policy moves in an appropriate direction vs a uniformly random policy, from
    the same situations (forks; see the module docstring): {"learned": {appropriate, total, rate},
    "random": {...}, "improvement": learned_rate / random_rate - 1, "keep_max": the same with the
    keep-R_MAX count}."""
    weights_dir = Path(weights_dir or nets.WEIGHTS_DIR)
    learned = skill.Anticipate.load(weights_dir)
    cfg_meta = learned.table.meta.get('config', {})
    cfg = Config(**{k: v for k, v in cfg_meta.items() if k in Config.__dataclass_fields__ and k != 'out'})
    # the table's own setting, or (for one trained with --eval-episodes 0) the default
    episodes = episodes or cfg.eval_episodes or Config.eval_episodes
    rng = np.random.default_rng(seed)
    rand = np.random.default_rng(seed + 1)
    policies = {'learned': lambda st: 0 if st is None else learned.best(st),
                'random': lambda st: int(rand.integers(N_ACTIONS))}
    totals = {name: [0, 0, 0] for name in policies}
    chunk = 50
    for start in range(0, episodes, chunk):
        n = min(chunk, episodes - start)
        game = Anticipating(n, seed + start, cfg)
        worlds = list(range(n))
        for b in worlds:
            game.reset(b, sample_situation(rng, cfg))
        game.warm_up(worlds)
        for name, c in compare(game, worlds, policies, cfg.eval_steps).items():
            totals[name] = [x + y for x, y in zip(totals[name], c)]
    result = _rates(totals, 0)
    result['keep_max'] = _rates(totals, 1)
    result['situations'] = episodes * cfg.eval_steps
    result['paper_improvement'] = 0.7
    return result
