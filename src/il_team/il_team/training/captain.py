"""Training and evaluation of the captain: Q-TD over the formations (the paper's "Team Strategy Layer").

The captain is one player of the team (uniform number `captain`). Every `decision_period` (100) cycles it
discretises the game from ITS OWN world model, exactly as the captain node does (il_team.captain.observe on
that player's WorldModel in the Arena: 1944 states), and chooses a formation (a set of home areas,
il_individual.formations) for its whole team. The reward of a decision is how far the ball advanced towards
the opponents' goal (team frame x, ground truth) over the following 100 cycles. The Q-table is learned by
one-step Q-TD on each decision:

    Q(s, a) += step * (r + gamma * max_a' Q(s', a') - Q(s, a)),   step = max(alpha, 1 / n(s, a))

(with the default alpha 0 every estimate is the mean of its targets; the last window of a match is terminal:
target r).
A run meets most of the 1944 states once or never, and one window's reward is noisy (spread ~25 m) next to
what the formations differ by, so the values acted on, bootstrapped from and shipped back off to a Q-TD table
over the ball's band alone, and that one to a Q-TD table of each formation overall, each level weighted by how
often it was tried (`Learner`, `prior_visits`, `band_prior_visits`).

Ball advance across a reset: the referee puts the ball back on the centre spot when a goal is scored and at
half time; those jumps are not play and are not counted (`ball_advance`): a goal we score counts as the
ball's run up to the goal line, and the return of a whole match telescopes to about
52.5 m x goal difference + where the ball ends.

Matches: full matches (two halves, kick-offs, goals, set plays by the referee) on the vectorised simulator
core, `batch` matches at once, both teams played by their individual strategy and basic skills through
their own world models (il_individual.training.play.TeamPlay), all frozen. Our (left) team learns; the
right team's captain is drawn from `opponents` in turn: `scripted` (il_team.captain.ScriptedCaptain: by the
ball's third), `random` (a random formation at each decision) and `fixed:<formation>`.

Cost (the reason for the defaults): every player's decisions are Python, about 0.5 ms per player and cycle
on this machine, so the paper's 11 v 11 matches of 6000 cycles would take minutes each. The default trains
on 5 v 5 matches of 2 x 500 cycles (about 3.6 s a match on an idle core, 5.6 s on this shared machine; the
cost is per player-cycle, so more worlds in the batch or shorter matches give no more decisions per second);
`--players 11 --half-time 3000` gives the full game at about 100 times the cost.

Why the captain needs the back-off and many matches: one window's reward spreads about 25 m (a goal is a
run of up to 52.5 m), while the formations' mean rewards differ by a few metres and a match's goal
difference spreads about 1 goal; so a formation is switched to only where the evidence for it outweighs
the best formation overall, and an evaluation needs tens of matches per captain for its intervals to mean
anything. `window_reward_by_ball_band` in the metrics is that evidence, from every training decision.

`evaluate` plays the learned captain, each fixed formation and the random captain against the same
opponents with the same seeds, in the settings the Q-table was trained in (its meta).
"""
from __future__ import annotations

import dataclasses
import json
import math
import random
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from il_msgs_py import paths
from il_msgs_py.contract import PLAY_MODES
from il_msgs_py.field import FIELD
from il_skills import nets
from il_skills.training.common import (LOWER_DIR_HELP, ConfigError, Hyperparameters, config_json, evaluated_lower_dir,
                                       hp, lower_dir_problem, mean_interval, ordered, progress, writable_dir,
                                       write_metrics)

from .. import captain

NAME = 'captain'
DEFAULT_OUT = Path(__file__).resolve().parents[1] / 'weights'
DEFAULT_OPPONENTS = 'scripted,random,fixed:half_half,fixed:offensive,fixed:defensive'
DEFAULT_EVAL_MATCHES = 60
# the referee teleports the ball to the centre spot when it switches to these modes (kick-off, half time)
RESET_MODES = np.array([PLAY_MODES.index(m) for m in ('before_kick_off', 'kick_off_l', 'kick_off_r')])
HALF_LENGTH = FIELD.pitch_length / 2
CHOICES = ('learned', 'scripted', 'random')      # the dribble-or-pass choices of il_individual.strategy


@dataclass
class Config(Hyperparameters):
    """Q-TD of the captain's formation choice in full (small) matches."""

    seed: int = hp(0, 'random seed: the same seed gives the same Q-table', within='[0, inf)')
    out: Path = hp(DEFAULT_OUT, 'where captain.npz, captain.metrics.json and captain.png are written')
    players: int = hp(5, 'players a side (the paper: 11; 5 keeps a match affordable on a shared 2-core machine)',
                      within='[1, 11]')
    half_time: int = hp(500, 'cycles per half (the paper: 3000); a match is two halves', within='[1, inf)')
    matches: int = hp(360, 'training matches (with 120 the formations\' overall mean rewards lay within '
                      'one another\'s intervals)', within='[1, inf)')
    batch: int = hp(5, 'matches played at once (worlds of one simulator batch); 5 = one against each default '
                    'opponent per round', within='[1, inf)')
    decision_period: int = hp(100, "cycles between the captain's decisions = the reward window", within='[1, inf)')
    captain: int = hp(2, "the captain's uniform number, on both sides (must be <= players)", within='[1, 11]')
    alpha: float = hp(0.0, 'least Q-TD step size (0: every estimate is the mean of all its targets). One '
                      "window's reward spreads ~25 m: a least step of 0.01 keeps only the last ~200 targets, a "
                      'standard error of ~1.8 m, about what the formations differ by', within='[0, 1]')
    gamma: float = hp(0.5, 'discount per decision (per 100 cycles): a formation is judged mostly by the next '
                       'few windows; a long horizon adds the noise of many windows', within='[0, 1]')
    prior_visits: float = hp(100_000.0, "weight, in visits, of the ball band's Q-values in a state's (the back-off "
                             'of rarely seen states; 0: the plain table). 1e5, more than a run visits any state: '
                             "every state plays its band's values, because at 360 matches the states' own "
                             'estimates (weight 50) cost 0.24 goals a match over 300 evaluation matches',
                             within='[0, inf)')
    band_prior_visits: float = hp(100.0, "weight, in visits, of a formation's overall Q-value in a ball band's "
                                  '(0: each band on its own)', within='[0, inf)')
    epsilon_start: float = hp(1.0, 'exploration rate of the first match', within='[0, 1]')
    epsilon_end: float = hp(0.5, 'exploration rate once the decay is over (off-policy Q-TD: what is learned '
                            'is the greedy policy; exploring keeps every formation tried in every band)',
                            within='[0, 1]')
    epsilon_decay: float = hp(0.5, 'share of the training matches over which epsilon falls linearly', within='[0, 1]')
    opponents: str = hp(DEFAULT_OPPONENTS, "the right team's captains (comma separated), one per match in turn: "
                        'scripted, random, fixed:<formation>')
    choice: str = hp('learned', "both teams' dribble-or-pass choice", choices=CHOICES)
    lower_dir: str = hp('', "both teams' skills and dribble-or-pass net: " + LOWER_DIR_HELP)
    eval_matches: int = hp(0, 'after training, evaluate with this many matches per captain into the metrics '
                           '(0: skip; `il eval team` does it on its own)', within='[0, inf)')

    def relations(self) -> list[str | None]:
        return [ordered(self, 'captain', 'players'), lower_dir_problem(self)]


# -- the reward ----------------------------------------------------------------------------------------------
def ball_advance(prev_x, x, reset=None, goal=None) -> np.ndarray:
    """One cycle's advance of the ball towards the opponents' goal (team frame x, metres). The referee's
    resets are not play: where it put the ball back on the centre spot (`reset`: a kick-off, half time) the
    advance is 0, and where a goal was scored this cycle (`goal`: +1 ours, -1 theirs; the ball is reset in the
    same cycle) it is the run from prev_x to the goal line (+-52.5 m)."""
    prev_x, x = np.asarray(prev_x, np.float64), np.asarray(x, np.float64)
    d = x - prev_x
    if reset is not None:
        d = np.where(reset, 0.0, d)
    if goal is not None:
        goal = np.asarray(goal)
        d = np.where(goal > 0, HALF_LENGTH - prev_x, np.where(goal < 0, -HALF_LENGTH - prev_x, d))
    return d


def cycle_advance(world, report, prev_x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(advance of the ball for the LEFT team in each world this cycle, the ball's x now) from the simulator's
    world after a step and that step's report; prev_x is the ball's x before the step."""
    x = world.ball_pos[:, 0].astype(np.float64)
    reset = report.mode_changed & np.isin(world.play_mode, RESET_MODES)
    goal = np.sign(report.goals[:, 0] - report.goals[:, 1])
    return ball_advance(prev_x, x, reset, goal), x.copy()


# -- captains ------------------------------------------------------------------------------------------------
def make_captain(name: str, formations: list[str], rng: random.Random, table: nets.QTable | None = None):
    """An il_team.captain policy by name: learned (needs table), scripted, random, fixed:<formation>."""
    if name == 'learned':
        return captain.LearnedCaptain(table, formations)
    if name == 'scripted':
        return captain.ScriptedCaptain(formations)
    if name == 'random':
        return captain.RandomCaptain(formations, rng)
    if name.startswith('fixed:') and name.split(':', 1)[1] in formations:
        return captain.FixedCaptain(name.split(':', 1)[1])
    raise ValueError(f"unknown captain {name!r}: expected learned, scripted, random or fixed:<formation> "
                     f'with a formation among {formations}')


def parse_opponents(text: str, formations: list[str]) -> list[str]:
    names = [s.strip() for s in str(text).split(',') if s.strip()]
    if not names:
        raise ConfigError('opponents: at least one captain is needed')
    for n in names:
        if n == 'learned':
            raise ConfigError('opponents: the learned captain cannot be its own opponent here')
        try:
            make_captain(n, formations, random.Random(0))
        except ValueError as e:
            raise ConfigError(f'opponents: {e}') from None
    return names


def lower_layers(lower_dir='') -> dict:
    """Each frozen layer under the captain -> its weights file as the records name it, with its sha256."""
    from il_individual.training.play import choice_file
    from il_skills.skills import LEARNED
    files = {name: nets.lower_file(lower_dir, f'{name}.npz', nets.WEIGHTS_DIR) for name in LEARNED}
    files['dribble_pass'] = choice_file(lower_dir)
    return paths.fingerprints(files)


# -- the environment: B matches of TeamPlay ------------------------------------------------------------------
class MatchEnv:
    """`len(opponents)` full matches at once: our (left) team's formation is set from outside (the captain
    being trained or evaluated); the right team's by its own captain policy, which observes through its own
    captain player's world model. The trainer calls, every cycle, observe() then (at a decision) state() and
    set_formation(), then act(), which returns the ball's advance for the left team this cycle."""

    def __init__(self, players: int, half_time: int, captain_unum: int, choice: str, opponents: list[str],
                 period: int, seed: int, lower_dir: str = ''):
        from il_individual.training.play import TeamPlay, TeamSpec
        from il_skills.training.arena import Arena
        from il_sim.core.params import ServerParams
        if not 1 <= captain_unum <= players:
            raise ValueError(f'captain {captain_unum} is not a player of a team of {players}')
        params = dataclasses.replace(ServerParams(), half_time=int(half_time))
        self.batch = len(opponents)
        self.arena = Arena(self.batch, players, players, seed=seed, params=params)
        self.play = TeamPlay(self.arena, TeamSpec(choice=choice, seed=seed, lower_dir=lower_dir),
                             TeamSpec(choice=choice, seed=seed + 1, lower_dir=lower_dir))
        self.formations = sorted(self.play.formations)
        self.opponents = [make_captain(n, self.formations, random.Random(seed * 1009 + b))
                          for b, n in enumerate(opponents)]
        w = self.arena.sim.world
        self.cap = {'left': w.index(0, captain_unum), 'right': w.index(1, captain_unum)}
        self.cycles = params.halves * params.half_time
        self.period = int(period)
        self.t = 0
        self.prev_x = w.ball_pos[:, 0].astype(np.float64).copy()

    def observe(self) -> None:
        self.arena.observe(self.play.players)

    def state(self, b: int, side: str = 'left') -> int:
        """The captain's state from its own world model (as the captain node computes it)."""
        return captain.state_index(captain.observe(self.arena.models[b][self.cap[side]]))

    def set_formation(self, b: int, name: str) -> None:
        self.play.set_formation(b, 'left', name)

    def act(self) -> np.ndarray:
        if self.t % self.period == 0:
            for b, opp in enumerate(self.opponents):
                self.play.set_formation(b, 'right', opp.choose(self.state(b, 'right')))
        report = self.arena.step({(b, p): self.play.command(b, p)
                                  for b in range(self.batch) for p in self.play.players})
        d, self.prev_x = cycle_advance(self.arena.sim.world, report, self.prev_x)
        self.t += 1
        return d

    def score(self) -> np.ndarray:
        """(B, 2): goals of the left (ours) and the right team."""
        return self.arena.sim.world.score.astype(int).copy()


def real_env(cfg_like: dict, opponents: list[str], seed: int) -> MatchEnv:
    return MatchEnv(cfg_like['players'], cfg_like['half_time'], cfg_like['captain'], cfg_like['choice'],
                    opponents, cfg_like['decision_period'], seed, cfg_like['lower_dir'])


def play_round(env, columns: list[str], choose, period: int, on_transition=None) -> dict:
    """Play env's matches to the end. choose(b, state) -> column index, every `period` cycles; after each
    window on_transition(b, s, a, r, s_next or None at the end). Returns per world the window rewards, the
    (state, column) decisions and the score."""
    B = env.batch
    prev: list[tuple[int, int] | None] = [None] * B
    acc = np.zeros(B)
    rewards = [[] for _ in range(B)]
    decisions = [[] for _ in range(B)]
    for t in range(env.cycles):
        env.observe()
        if t % period == 0:
            for b in range(B):
                s = env.state(b)
                if prev[b] is not None:
                    rewards[b].append(float(acc[b]))
                    if on_transition is not None:
                        on_transition(b, prev[b][0], prev[b][1], float(acc[b]), s)
                a = int(choose(b, s))
                env.set_formation(b, columns[a])
                prev[b], acc[b] = (s, a), 0.0
                decisions[b].append((s, a))
        acc += env.act()
    for b in range(B):
        if prev[b] is not None:
            rewards[b].append(float(acc[b]))
            if on_transition is not None:
                on_transition(b, prev[b][0], prev[b][1], float(acc[b]), None)
    return {'rewards': rewards, 'decisions': decisions, 'score': env.score()}


# -- Q-TD ------------------------------------------------------------------------------------------------------
class Learner:
    """Q-TD over the captain's 1944 states, backed off through two coarser Q-TD tables.

    `q` / `visits` are the Q-table over (state, formation), updated by one-step Q-TD. A match of 1000 cycles
    has only 10 decisions and they scatter over hundreds of states, so most states are met once or never, and
    one window's reward is very noisy (its spread is about 25 m, a goal alone is a run of up to 52.5 m, while
    the formations' mean values differ by a few metres). Two coarser Q-TD tables learn from the same
    transitions: `qc` over the ball's band alone (6 states) and `qg` over no state at all (the value of each
    formation whatever the game: what the best fixed formation is judged by). The values acted on,
    bootstrapped from and shipped shrink each level towards the next coarser one, weighted by how often it
    was tried:

        Qb(b, a) = (nc(b, a) Qc(b, a) + kb (Qg(a) + Lb)) / (nc(b, a) + kb),     kb = band_prior_visits
        Q'(s, a) = (n(s, a) Q(s, a)  + k  (Qb(band(s), a) + Ls)) / (n(s, a) + k),  k  = prior_visits

    where Lb (Ls) is the band's (state's) level against the coarser values, the visit-weighted mean of
    Qc(b, .) - Qg(.) (of Q(s, .) - Qb(band(s), .)): what is shrunk is how the formations differ, not how good
    the game situation is. So a state (a band) tried often follows its own estimate, a rarely seen one what was
    learned of its ball band (of the formation overall): a formation is switched to only where the evidence
    for it outweighs that of the best formation overall (k = kb = 0: the plain tables, each untried
    state-action taking the coarser value moved to the row's level)."""

    def __init__(self, n_actions: int, alpha: float, gamma: float, prior_visits: float,
                 band_prior_visits: float = 0.0):
        self.q = np.zeros((captain.N_STATES, n_actions))
        self.visits = np.zeros((captain.N_STATES, n_actions), np.int64)
        self.qc = np.zeros((captain.PARTITIONS, n_actions))
        self.visits_c = np.zeros((captain.PARTITIONS, n_actions), np.int64)
        self.qg = np.zeros((1, n_actions))
        self.visits_g = np.zeros((1, n_actions), np.int64)
        self.alpha, self.gamma, self.k, self.kb = alpha, gamma, prior_visits, band_prior_visits

    @staticmethod
    def _shrink(q, n, k, prior):
        """Shrink a row's differences between formations (not its level) towards the prior's: the prior is
        first moved to the row's own level, the visit-weighted mean of q - prior. Without that move, a formation
        tried less would be pulled, with the row's level, towards the prior's level: up in the bands where
        the ball is lost (their values lie far below the overall ones), down where it is won."""
        n = n.astype(np.float64)
        tried = n.sum()
        level = float(np.dot(n, q - prior) / tried) if tried > 0 else 0.0
        w = np.divide(n, n + k, out=np.zeros_like(n), where=(n + k) > 0)
        return w * q + (1.0 - w) * (prior + level)

    def band_values(self, band: int) -> np.ndarray:
        """Qb: the ball band's values shrunk towards the formations' overall values."""
        return self._shrink(self.qc[band], self.visits_c[band], self.kb, self.qg[0])

    def values(self, s: int) -> np.ndarray:
        return self._shrink(self.q[s], self.visits[s], self.k, self.band_values(s % captain.PARTITIONS))

    def table(self) -> np.ndarray:
        return np.stack([self.values(s) for s in range(captain.N_STATES)]).astype(np.float32)

    def update(self, s: int, a: int, r: float, s_next: int | None) -> float:
        """One Q-TD step on (s, a) (and on its band, and overall); returns the TD error of the table."""
        end = s_next is None
        boot = 0.0 if end else self.gamma * float(self.values(s_next).max())
        boot_c = 0.0 if end else self.gamma * float(self.band_values(s_next % captain.PARTITIONS).max())
        boot_g = 0.0 if end else self.gamma * float(self.qg[0].max())
        err = td_step(self.q, self.visits, s, a, r + boot, self.alpha)
        td_step(self.qc, self.visits_c, s % captain.PARTITIONS, a, r + boot_c, self.alpha)
        td_step(self.qg, self.visits_g, 0, a, r + boot_g, self.alpha)
        return err


def td_step(q: np.ndarray, visits: np.ndarray, s: int, a: int, target: float, alpha: float) -> float:
    """Q(s, a) += step (target - Q(s, a)), step = max(alpha, 1 / n(s, a)); returns the error."""
    visits[s, a] += 1
    step = max(alpha, 1.0 / visits[s, a])
    err = target - float(q[s, a])
    q[s, a] += step * err
    return err


def greedy(q_row: np.ndarray, rng: np.random.Generator) -> int:
    best = np.flatnonzero(q_row == q_row.max())
    return int(best[0] if len(best) == 1 else rng.choice(best))


def epsilon_at(cfg: Config, match: int) -> float:
    span = max(1.0, cfg.epsilon_decay * cfg.matches)
    f = min(1.0, match / span)
    return cfg.epsilon_start + (cfg.epsilon_end - cfg.epsilon_start) * f


def _setting(cfg: Config) -> dict:
    return {'players': cfg.players, 'half_time': cfg.half_time, 'captain': cfg.captain, 'choice': cfg.choice,
            'decision_period': cfg.decision_period, 'lower_dir': cfg.lower_dir}


def train(cfg: Config, env_factory=None) -> dict:
    """Q-TD of the captain; writes <out>/captain.{npz,metrics.json,png}, returns the metrics. env_factory
    (setting, opponents, seed) -> env stands in for the matches in tests (default: MatchEnv)."""
    writable_dir(cfg.out)
    t0 = time.time()
    random.seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    from il_individual import formations as fm
    columns = sorted(fm.load_dir())
    opponents = parse_opponents(cfg.opponents, columns)
    setting = _setting(cfg)
    layers = lower_layers(cfg.lower_dir)
    make_env = env_factory or real_env
    learner = Learner(len(columns), cfg.alpha, cfg.gamma, cfg.prior_visits, cfg.band_prior_visits)
    q, visits = learner.q, learner.visits
    curve = {'match': [], 'reward_per_window': [], 'goal_difference': [], 'epsilon': [], 'opponent': []}
    td_errors = []
    transitions = []
    rounds = math.ceil(cfg.matches / cfg.batch)
    bar = progress(cfg.matches, 'captain Q-TD (matches)')
    done = 0
    for r in range(rounds):
        n = min(cfg.batch, cfg.matches - done)
        opp = [opponents[(done + b) % len(opponents)] for b in range(n)]
        eps = [epsilon_at(cfg, done + b) for b in range(n)]
        env = make_env(setting, opp, cfg.seed * 100_003 + r)

        def choose(b, s):
            if rng.random() < eps[b]:
                return int(rng.integers(len(columns)))
            return greedy(learner.values(s), rng)

        def learn(b, s, a, rew, s_next):
            td_errors.append(abs(learner.update(s, a, rew, s_next)))
            transitions.append((s, a, rew))

        out = play_round(env, columns, choose, cfg.decision_period, learn)
        for b in range(n):
            curve['match'].append(done + b + 1)
            curve['reward_per_window'].append(float(np.mean(out['rewards'][b])))
            curve['goal_difference'].append(int(out['score'][b, 0] - out['score'][b, 1]))
            curve['epsilon'].append(round(eps[b], 4))
            curve['opponent'].append(opp[b])
        done += n
        bar.update(n)
        bar.set_postfix(states=int((visits.sum(1) > 0).sum()),
                        gd=f"{np.mean(curve['goal_difference']):+.2f}",
                        adv=f"{np.mean(curve['reward_per_window']):+.1f}")
    bar.close()
    seconds = time.time() - t0

    shipped = learner.table()
    visited = visits.sum(1) > 0
    meta = {
        'name': NAME, 'formations': columns, 'states': captain.N_STATES,
        'state': 'il_team.captain: (((us_band*3 + us_spread)*6 + them_band)*3 + them_spread)*6 + ball_band, '
                 "from the captain's own world model",
        'reward': 'ball advance towards the opponents\' goal (team frame x, truth) over the decision period; '
                  'kick-off resets not counted',
        'algorithm': 'one-step Q-TD, step max(alpha, 1/n(s,a)), epsilon-greedy exploration; q = (n Q + k Qb) / '
                     '(n + k), Qb = (nc Qc + kb Qg) / (nc + kb), Qc the Q-TD table over the ball band alone, Qg '
                     'over no state (a formation overall), k = prior_visits, kb = band_prior_visits '
                     '(il_team.training.captain.Learner); visits holds the true counts',
        'prior_visits': cfg.prior_visits, 'band_prior_visits': cfg.band_prior_visits,
        'band_q': [[round(float(v), 3) for v in row] for row in learner.qc],
        'global_q': [round(float(v), 3) for v in learner.qg[0]],
        'opponents': opponents, 'matches': cfg.matches, 'seed': cfg.seed, 'alpha': cfg.alpha, 'gamma': cfg.gamma,
        'batch': cfg.batch, **setting, 'lower_layers': layers,
        'recreate': 'il train captain',
    }
    cfg.out = Path(cfg.out)
    table = nets.QTable(shipped, visits.astype(np.int32), meta)
    table.save(cfg.out / f'{NAME}.npz')

    greedy_choice = np.argmax(shipped, axis=1)
    by_band = {}
    for band in range(captain.PARTITIONS):
        rows = visited & (np.arange(captain.N_STATES) % captain.PARTITIONS == band)
        by_band[str(band)] = {c: int(((greedy_choice == i) & rows).sum()) for i, c in enumerate(columns)}
    half = max(1, len(curve['match']) // 2)
    metrics = {
        'config': config_json(cfg),
        'setting': dict(setting, note=f"{cfg.players} v {cfg.players}, 2 x {cfg.half_time} cycles, not the "
                        "paper's 11 v 11 of 2 x 3000 cycles: every player's decisions are Python (~0.5 ms per "
                        'player-cycle), so full-size matches are too slow for a training run of minutes on 2 '
                        'CPU cores'),
        'lower_layers': layers,
        'formations': columns,
        'opponents': opponents,
        'seconds': round(seconds, 1),
        'player_cycles': int(cfg.matches * 2 * cfg.players * 2 * cfg.half_time) if env_factory is None else None,
        'decisions': int(visits.sum()),
        'states_visited': int(visited.sum()),
        'state_actions_visited': int((visits > 0).sum()),
        'states_all_formations_tried': int((visits > 0).all(axis=1).sum()),
        'visits_per_formation': {c: int(visits[:, i].sum()) for i, c in enumerate(columns)},
        'mean_q_visited': {c: round(float(q[visits[:, i] > 0, i].mean()), 3) if (visits[:, i] > 0).any() else None
                           for i, c in enumerate(columns)},
        'greedy_choice_of_visited_states_by_ball_band': by_band,
        'band_q': {str(b): {c: round(float(learner.qc[b, i]), 2) for i, c in enumerate(columns)}
                   for b in range(captain.PARTITIONS)},
        'band_visits': {str(b): {c: int(learner.visits_c[b, i]) for i, c in enumerate(columns)}
                        for b in range(captain.PARTITIONS)},
        'band_q_shrunk': {str(b): {c: round(float(v), 2) for c, v in zip(columns, learner.band_values(b))}
                          for b in range(captain.PARTITIONS)},
        'global_q': {c: round(float(learner.qg[0, i]), 2) for i, c in enumerate(columns)},
        'global_visits': {c: int(learner.visits_g[0, i]) for i, c in enumerate(columns)},
        'window_reward_by_ball_band': reward_evidence(transitions, columns),
        'mean_abs_td_error_first_half': round(float(np.mean(td_errors[:len(td_errors) // 2] or [0])), 3),
        'mean_abs_td_error_second_half': round(float(np.mean(td_errors[len(td_errors) // 2:] or [0])), 3),
        'training': {
            'reward_per_window_first_half': round(float(np.mean(curve['reward_per_window'][:half])), 3),
            'reward_per_window_second_half': round(float(np.mean(curve['reward_per_window'][half:])), 3),
            'goal_difference_first_half': round(float(np.mean(curve['goal_difference'][:half])), 3),
            'goal_difference_second_half': round(float(np.mean(curve['goal_difference'][half:])), 3),
        },
        'curve': curve,
    }
    write_metrics(cfg.out / f'{NAME}.metrics.json', metrics)     # the training's outputs stand on their own
    plot(cfg.out / f'{NAME}.png', curve)
    if cfg.eval_matches > 0 and env_factory is None:
        metrics['evaluation'] = evaluate(cfg.seed + 1, cfg.eval_matches, cfg.out)
        write_metrics(cfg.out / f'{NAME}.metrics.json', metrics)
        plot(cfg.out / f'{NAME}.png', curve, metrics['evaluation'])
    return metrics


def reward_evidence(transitions, columns: list[str]) -> dict:
    """The evidence under the Q-values: per ball band at the decision (and 'all'), per formation, the mean
    reward of the window that followed (ball advance, m) with its 95% interval and count, over every training
    decision (mostly exploratory)."""
    s = np.array([t[0] for t in transitions], np.int64)
    a = np.array([t[1] for t in transitions], np.int64)
    r = np.array([t[2] for t in transitions], np.float64)
    out = {}
    for key in [str(b) for b in range(captain.PARTITIONS)] + ['all']:
        rows = np.ones(len(s), bool) if key == 'all' else (s % captain.PARTITIONS == int(key))
        out[key] = {}
        for i, c in enumerate(columns):
            v = r[rows & (a == i)]
            if len(v):
                m, ci = mean_interval(v)
                out[key][c] = {'mean': round(m, 2), 'ci': [round(x, 2) for x in ci], 'n': int(len(v))}
    return out


def _moving(ys, k):
    ys = np.asarray(ys, np.float64)
    if len(ys) == 0:
        return ys
    c = np.cumsum(np.insert(ys, 0, 0.0))
    return np.array([(c[i + 1] - c[max(0, i + 1 - k)]) / (i + 1 - max(0, i + 1 - k)) for i in range(len(ys))])


def plot(path: Path, curve: dict, evaluation: dict | None = None) -> None:
    """Learning curve: reward per decision window and goal difference per training match."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    path.parent.mkdir(parents=True, exist_ok=True)
    xs = curve['match']
    k = max(1, min(8, len(xs) // 4))
    fig, axes = plt.subplots(2, 1, figsize=(7, 6), dpi=110, sharex=True)
    for ax, key, label in ((axes[0], 'reward_per_window', 'ball advance per 100-cycle window (m)'),
                           (axes[1], 'goal_difference', 'goal difference per match')):
        ax.plot(xs, curve[key], '.', alpha=0.45, label='match')
        ax.plot(xs, _moving(curve[key], k), '-', label=f'moving mean of {k}')
        ax.axhline(0.0, color='grey', lw=0.8)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    if evaluation:
        for i, (name, res) in enumerate(evaluation['captains'].items()):
            axes[1].axhline(res['goal_difference'], ls='--', lw=1.0, color=f'C{i + 2}',
                            label=f"eval {name}: {res['goal_difference']:+.2f}")
        axes[1].legend(loc='lower right', fontsize=7, ncol=2)
    ax2 = axes[0].twinx()
    ax2.plot(xs, curve['epsilon'], color='grey', lw=0.8, ls=':')
    ax2.set_ylabel('epsilon', color='grey')
    axes[0].legend(loc='upper left', fontsize=8)
    axes[0].set_title('captain Q-TD over the formations (left team learning)')
    axes[1].set_xlabel('training match')
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


# -- evaluation ------------------------------------------------------------------------------------------------
def _paired(a: dict, b: dict, key: str) -> tuple[float, list[float]]:
    return mean_interval(np.array(a[f'per_match_{key}']) - np.array(b[f'per_match_{key}']))


def paired_difference(a: dict, b: dict) -> dict:
    """a's goal difference and ball advance minus b's, match by match (same opponent and seed): mean, 95% CI."""
    out = {}
    for key in ('goal_difference', 'ball_advance'):
        m, ci = _paired(a, b, key)
        out[key], out[f'{key}_ci'] = round(m, 3), [round(x, 3) for x in ci]
    return out


def _play_captain(name: str, table, setting: dict, opponents: list[str], n: int, batch: int, seed: int,
                  columns: list[str], bar) -> dict:
    """n matches of our captain `name` against opponents[i % len], match i's seeds fixed by (seed, i)."""
    gd, adv, gf, ga, opp_of = [], [], [], [], []
    by_band = {str(k): {c: 0 for c in columns} for k in range(captain.PARTITIONS)}
    for r in range(math.ceil(n / batch)):
        ids = list(range(r * batch, min(n, (r + 1) * batch)))
        opp = [opponents[i % len(opponents)] for i in ids]
        env = real_env(setting, opp, seed * 100_003 + r)
        pol = make_captain(name, columns, random.Random(seed * 7 + r), table)
        index = {c: i for i, c in enumerate(columns)}

        def choose(b, s):
            f = pol.choose(s)
            by_band[str(s % captain.PARTITIONS)][f] += 1
            return index[f]

        out = play_round(env, columns, choose, setting['decision_period'])
        for b in range(len(ids)):
            s = out['score'][b]
            gf.append(int(s[0]))
            ga.append(int(s[1]))
            gd.append(int(s[0] - s[1]))
            adv.append(round(float(np.sum(out['rewards'][b])), 2))
            opp_of.append(opp[b])
        bar.update(len(ids))
    m, ci = mean_interval(gd)
    am, aci = mean_interval(adv)
    return {'goal_difference': round(m, 3), 'goal_difference_ci': [round(x, 3) for x in ci],
            'ball_advance': round(am, 2), 'ball_advance_ci': [round(x, 2) for x in aci],
            'goals_for': int(sum(gf)), 'goals_against': int(sum(ga)), 'matches': len(gd),
            'per_match_goal_difference': gd, 'per_match_ball_advance': adv,
            'choices_by_ball_band': by_band, '_opponents': opp_of}


def evaluate(seed: int = 0, episodes: int | None = None, weights_dir: Path | None = None, lower_dir=None) -> dict:
    """The learned captain against each fixed formation and the random captain: `episodes` matches each
    (default DEFAULT_EVAL_MATCHES), the same opponents and seeds for every captain, in the Q-table's own
    training setting. Per captain: mean goal difference and ball advance (m, whole match) per match with 95%
    intervals, and how often it chose each formation by the ball's band; the learned minus each other captain,
    match by match (paired), with its interval: the target is met when the one minus the best fixed formation
    (best_fixed) lies above 0. Both teams' lower layers: lower_dir's files (default: weights_dir's) where they
    are there, else the shipped ones."""
    n = int(episodes or DEFAULT_EVAL_MATCHES)
    path = Path(weights_dir or DEFAULT_OUT) / f'{NAME}.npz'
    table = nets.QTable.load(path, NAME)
    table.check(NAME, states=captain.N_STATES, meta=captain.META)
    meta = table.meta
    columns = list(meta['formations'])
    setting = {k: meta[k] for k in ('players', 'half_time', 'captain', 'decision_period')}
    setting['choice'] = meta.get('choice')
    if setting['choice'] not in CHOICES:
        raise ConfigError(f"choice must be one of {', '.join(CHOICES)}, got {setting['choice']!r}")
    setting['lower_dir'] = evaluated_lower_dir(weights_dir, lower_dir)
    opponents = list(meta.get('opponents') or parse_opponents(DEFAULT_OPPONENTS, columns))
    batch = int(meta.get('batch', 4))
    names = ['learned'] + [f'fixed:{c}' for c in columns] + ['random']
    t0 = time.time()
    bar = progress(n * len(names), 'captain evaluation (matches)')
    results = {name: _play_captain(name, table, setting, opponents, n, batch, seed, columns, bar) for name in names}
    bar.close()
    for res in results.values():
        res.pop('_opponents')
    fixed = [k for k in names if k.startswith('fixed:')]
    best = max(fixed, key=lambda k: results[k]['goal_difference'])
    _, best_ci = _paired(results['learned'], results[best], 'goal_difference')   # unrounded: it decides the target
    for name in names:                      # the random and fixed captains' choice tables say nothing new
        if name != 'learned':
            results[name].pop('choices_by_ball_band')
    return {
        'captains': results,
        'best_fixed': best,
        'learned_minus': {k: paired_difference(results['learned'], results[k]) for k in names if k != 'learned'},
        'target_met': bool(best_ci[0] > 0),
        'target': 'learned goal difference above the best fixed formation\'s, paired by opponent and seed, '
                  'with the 95% interval of the difference above 0',
        'matches_per_captain': n,
        'opponents': opponents,
        'setting': setting,
        'lower_layers': lower_layers(setting['lower_dir']),
        'seed': seed,
        'seconds': round(time.time() - t0, 1),
        'weights': paths.shown(path),
    }


if __name__ == '__main__':                  # pragma: no cover
    print(json.dumps(train(Config()), sort_keys=True))
