"""Train and evaluate the dribble-or-pass choice (the paper's "Dribble/Pass", individual strategy layer).

Scenario (as the paper): the learner (left 1) with the ball at its feet among four teammates (left 2-5) and
four opponents (right 1-4), all of them running the learned basic skills through their own world models.
Placement (global frame = the learner's team frame): the learner at x in [x_min, x_max], |y| <= y_max, its body
any way (within +-body_spread degrees of straight up the field), the ball BALL_AHEAD m in front of it; the
teammates mate_min..mate_max m away, the opponents opp_min..opp_max m away, mates_in_view / opps_in_view of
them within +-view_spread degrees of the learner's body (in its 90-degree view: by default all of them, so
that what decides the play-outs is what the learner's viewcone can show), the rest anywhere around it; no two
players nearer than SEPARATION m, everyone inside the field facing the ball. Every player watches for
`warmup` cycles (the learner keeps still) so that the world models have settled; then the learner's world
model gives the net's inputs (il_individual.dribble_pass.features: its own viewcone arcs and the goal
direction, from its own visual data, and the added features: the pass skill's max-min receiver among the
teammates it knows and its P(success), the closest opponents; il_individual.dribble_pass.FEATURES). A
configuration where the learner's model does not have the ball kickable or knows no teammate to pass to (the
individual layer never asks this choice there) is skipped.

Labels (as the paper: both decisions are tested on the same configuration): the warmed-up simulator state,
world models and random generators are copied (Simulator copies via il_skills.training.passing.fork_worlds)
and each decision is played out on copies of its own (see label_batch):

- dribble: the learner runs the dribble skill;
- pass: the learner kicks with the pass skill to its max-min receiver, which runs the intercept skill until
  it has the ball.

From then on whoever of the learner's team has the ball within kickable distance (ground truth) is the
owner and runs the dribble skill (teammates only dribble after receiving a pass: nobody passes again; the
passer cannot take the ball back in the PASS_LOCKOUT cycles after its kick); the other teammates `support`
('hold': face the ball, or 'anticipate': the anticipate skill with the owner as the passer) once the ball has
come within WATCH_RADIUS m of them, and stand still before that; all four opponents run the learned intercept
skill. A play-out ends when an opponent has the ball within kickable distance, the ball leaves the field or
play stops (a goal), or after `horizon` cycles. Its reward is the paper's:

    reward = (distance gained) - time_cost x (time consumed),

distance gained = the ball's advance in x towards the opponents' goal from the decision to the end (ground
truth, team frame), time consumed = the play-out's cycles. The play-outs are noisy (every noise source is
on: the same decision on the same configuration may be intercepted in one play-out and not in the next), so
each decision is played `repeats` times, each copy with noise of its own, and its reward is the mean. The
better decision is the target (1: pass). A configuration is a statistical tie, dropped, when its two mean
rewards are within their standard errors: |mean_pass - mean_dribble| < tie_z x (SE_pass + SE_dribble), SE =
the sample standard deviation of that decision's `repeats` rewards / sqrt(repeats) (and, optionally, when
they differ by less than `tie_margin` m); there the label is decided by the noise of the play-outs more than
by the situation. The metrics say how many were dropped and what fraction of the labelled configurations is
used; the held-out error is measured on the same kind of labels (held-out configurations that passed the same
rule), and so is the evaluation's error. The net (il_skills.training.common.train_mlp: back-propagation, Adam,
binary cross-entropy) is trained on the rest, `holdout` of it held out to measure the error; the learning
curve is drawn against minibatch iterations (the paper's unit).

What limits the error, and every lever measured against it for issue 4: the package's README
(src/il_individual/README.md, "What limits the dribble-or-pass net's error").

Evaluation (`il eval dribble-pass`): fresh configurations (a random stream no training run uses, whatever
the seed), both decisions played out on copies of each as above; the learned choice, always-dribble,
always-pass, a random choice and the oracle (the better one in hindsight) read off the same play-outs: the
distance gained per possession and the possession length (cycles until the opponents have the ball, or the
limit) with 95% intervals over the configurations, the reward, and the net's error on these situations
(ties dropped as in training; also split by clarity(): how clearly the play-outs tell the better decision)
beside its held-out error from training. Then every configuration is placed again and labelled again, with
noise of its own (`relabel`): how often the two labels agree tells how much of a label is set by what the
learner cannot see, and so the error that even a choice knowing the placement exactly would make against
these labels (relabel_agreement's `error_floor`).
"""
from __future__ import annotations

import copy
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from il_msgs_py import paths
from il_sim.core.params import NoiseConfig
from il_sim.core.state import PLAY_MODE
from il_skills import nets as skill_nets
from il_skills.skills import base
from il_skills.training.arena import Arena
from il_skills.training.common import (LOWER_DIR_HELP, Hyperparameters, config_json, evaluated_lower_dir, hp,
                                       lower_dir_problem, mean_interval, ordered, plot_curves, progress,
                                       seed_everything, train_mlp, writable_dir, write_metrics)

from .. import dribble_pass as runtime

NAME = runtime.NAME
FILE = runtime.FILE
PAPER = {'iterations': 15228, 'error': 0.05}
LEARNER = 0                     # player index of the learner (left 1)
N_MATES, N_OPPS = 4, 4
DRIBBLE, PASS = 0, 1
DECISIONS = ('dribble', 'pass')
BALL_AHEAD = 0.55               # m in front of the learner's body
SEPARATION = 2.5                # m between any two players at the start
WATCH_RADIUS = 10.0             # m: a teammate without the ball starts watching once the ball comes this near
PASS_LOCKOUT = 3                # cycles after its kick in which the passer cannot take the ball back
EVAL_STREAM = 0xE7A1             # evaluation placements: default_rng([seed, EVAL_STREAM]), never a training run's


@dataclass
class Config(Hyperparameters):
    """Learn dribble vs pass (back-propagation net) from the learner's viewcone and the goal direction."""

    seed: int = hp(0, 'random seed (placements, simulator, training)', within='[0, inf)')
    out: Path = hp(runtime.WEIGHTS_DIR, 'where dribble_pass.npz / .metrics.json / .png are written')
    lower_dir: str = hp('', "the basic skills' weights: " + LOWER_DIR_HELP)
    configurations: int = hp(3000, 'budget: configurations placed and played out both ways', within='[1, inf)')
    batch: int = hp(100, 'configurations simulated at once (each forked into a dribble and a pass copy)',
                    within='[1, inf)')
    warmup: int = hp(4, 'cycles every player watches before the decision (world models settle)', within='[0, inf)')
    horizon: int = hp(40, 'cycle limit of a play-out', within='[1, inf)')
    time_cost: float = hp(0.01, 'reward = distance gained - time_cost x cycles (the paper: 0.01)', within='[0, inf)')
    repeats: int = hp(5, 'play-outs of each decision per configuration (its reward: their mean)', within='[1, inf)')
    tie_z: float = hp(1.0, 'a configuration is a tie (dropped) when |mean pass - mean dribble| < tie_z x '
                           '(SE pass + SE dribble); 0: never', within='[0, inf)')
    tie_margin: float = hp(0.0, 'm: configurations whose two mean rewards differ by less are dropped too',
                           within='[0, inf)')
    support: str = hp('hold', "teammates without the ball: 'hold' or 'anticipate'", choices=('hold', 'anticipate'))
    x_min: float = hp(-40.0, 'learner x range, m (team frame)', within='[-52.5, 52.5]')
    x_max: float = hp(25.0, 'learner x range, m', within='[-52.5, 52.5]')
    y_max: float = hp(25.0, 'learner |y| at most, m', within='[0, 34]')
    body_spread: float = hp(180.0, "degrees: the learner's body within this of straight up the field",
                            within='[0, 180]')
    view_spread: float = hp(40.0, "degrees: players placed 'in view' are within this of the learner's body",
                            within='[0, 180]')
    mates_in_view: int = hp(4, 'teammates placed in view (the rest anywhere around the learner)', within='[0, 4]')
    opps_in_view: int = hp(4, 'opponents placed in view (the rest anywhere around the learner)', within='[0, 4]')
    mate_min: float = hp(5.0, 'teammates at least this far from the learner, m', within='[0, inf)')
    mate_max: float = hp(30.0, 'teammates at most this far, m', within='[0, inf)')
    opp_min: float = hp(3.0, 'opponents at least this far from the learner, m', within='[0, inf)')
    opp_max: float = hp(25.0, 'opponents at most this far, m', within='[0, inf)')
    hidden: int = hp(16, 'units per hidden layer', within='[1, inf)')
    layers: int = hp(1, 'hidden layers', within='[1, inf)')
    epochs: int = hp(40, 'training epochs (full passes over the training set)', within='[1, inf)')
    lr: float = hp(3e-3, 'Adam learning rate', within='(0, inf)')
    batch_size: int = hp(64, 'minibatch size', within='[1, inf)')
    weight_decay: float = hp(1e-3, 'Adam weight decay', within='[0, inf)')
    holdout: float = hp(0.2, 'share of the labelled configurations held out to measure the error', within='(0, 1)')
    eval_episodes: int = hp(300, 'configurations evaluated after training (0: none): il eval --seed <seed + 1>',
                            within='[0, inf)')
    data: str = hp('', "play-outs file: '' = play out and keep nothing; a path: reuse it when it holds this "
                       "scenario's play-outs (same seed and scenario settings), else play out and save there")

    def relations(self) -> list[str | None]:
        return [ordered(self, 'x_min', 'x_max'), ordered(self, 'mate_min', 'mate_max'),
                ordered(self, 'opp_min', 'opp_max'), lower_dir_problem(self)]


# the settings the play-outs depend on besides the skills' files (the rest: the labels, the net)
SCENARIO = ('seed', 'configurations', 'batch', 'warmup', 'horizon', 'repeats', 'support', 'x_min',
            'x_max', 'y_max', 'body_spread', 'view_spread', 'mates_in_view', 'opps_in_view', 'mate_min',
            'mate_max', 'opp_min', 'opp_max')


# ---------------------------------------------------------------------------------------------------------
# the basic skills (frozen)

SKILL_NAMES = ('intercept', 'pass', 'dribble', 'anticipate')


def skill_files(lower_dir='') -> dict[str, Path]:
    """Each skill the scenario uses -> its weights file: lower_dir's when it is there, else il_skills' shipped
    one (nets.lower_file)."""
    return {name: skill_nets.lower_file(lower_dir, f'{name}.npz', skill_nets.WEIGHTS_DIR) for name in SKILL_NAMES}


def load_skills(lower_dir='') -> dict:
    """The learned basic skills the scenario uses, by name (WeightsError names a missing or corrupt file)."""
    from il_skills.skills import anticipate, dribble, intercept, passing
    modules = {'intercept': intercept, 'pass': passing, 'dribble': dribble, 'anticipate': anticipate}
    return {name: modules[name].load(file.parent) for name, file in skill_files(lower_dir).items()}


def describe_skills(lower_dir='') -> dict:
    """Each skill's file as the records name it, with the start of its sha256 ('missing' when absent)."""
    return paths.fingerprints(skill_files(lower_dir))


# ---------------------------------------------------------------------------------------------------------
# configurations

@dataclass
class Situation:
    """One configuration, global frame (the learner on the left team): learner (x, y, body), mates, opps, and
    the ball's direction from the learner relative to its body (degrees; drawn when it is first placed, kept
    when the same configuration is placed again)."""

    learner: tuple[float, float, float]
    mates: list[tuple[float, float]]
    opps: list[tuple[float, float]]
    ball_angle: float | None = None


def _inside(x, y, margin, params) -> bool:
    f = params.field
    return abs(x) <= f.pitch_length / 2 - margin and abs(y) <= f.pitch_width / 2 - margin


def _polar(x, y, d, a):
    return x + d * math.cos(math.radians(a)), y + d * math.sin(math.radians(a))


def sample_situation(rng, params, cfg) -> Situation:
    while True:
        lx, ly = rng.uniform(cfg.x_min, cfg.x_max), rng.uniform(-cfg.y_max, cfg.y_max)
        body = rng.uniform(-cfg.body_spread, cfg.body_spread)
        taken = [(lx, ly)]
        groups = []
        for n, in_view, lo, hi in ((N_MATES, cfg.mates_in_view, cfg.mate_min, cfg.mate_max),
                                   (N_OPPS, cfg.opps_in_view, cfg.opp_min, cfg.opp_max)):
            pts = []
            for _ in range(100 * n):
                spread = cfg.view_spread if len(pts) < in_view else 180.0
                x, y = _polar(lx, ly, rng.uniform(lo, hi), body + rng.uniform(-spread, spread))
                if _inside(x, y, 1.5, params) and all(math.hypot(x - a, y - b) >= SEPARATION for a, b in taken):
                    pts.append((x, y))
                    taken.append((x, y))
                    if len(pts) == n:
                        break
            groups.append(pts)
        if len(groups[0]) == N_MATES and len(groups[1]) == N_OPPS:
            return Situation((lx, ly, body), groups[0], groups[1])


def place(arena: Arena, situations: list[Situation], rng) -> None:
    """Everything the learner can see comes from the situation (a situation placed again is placed the same);
    what it cannot (the others' faces, everyone's view phase) is drawn afresh."""
    sim = arena.sim
    for b, s in enumerate(situations):
        lx, ly, body = s.learner
        if s.ball_angle is None:
            s.ball_angle = rng.uniform(-10, 10)
        bx, by = _polar(lx, ly, BALL_AHEAD, body + s.ball_angle)
        sim.place_player(0, 1, lx, ly, body, worlds=[b])
        sim.place_ball(bx, by, worlds=[b])
        for side, pts in ((0, s.mates), (1, s.opps)):
            for k, (x, y) in enumerate(pts):
                face = math.degrees(math.atan2(by - y, bx - x)) + rng.uniform(-15, 15)
                sim.place_player(side, k + 1 + (side == 0), x, y, face, worlds=[b])
    w = sim.world
    w.view_phase[:] = rng.integers(0, 2, size=w.view_phase.shape)
    w.view_phase[:, LEARNER] = 0       # the learner's visuals come after steps 2, 4, ...: fresh at the decision
    sim.set_play_mode('play_on')
    arena.reset_models()


def warm_up(arena: Arena, cycles: int) -> None:
    """Everyone but the learner faces the ball for a few cycles; the learner keeps still."""
    players = list(range(arena.n_players))
    for _ in range(cycles):
        arena.observe(players)
        arena.step({(b, p): base.hold(arena.models[b][p]) for b in range(arena.batch) for p in players[1:]})
    arena.observe(players)


def receiver_of(wm, skills):
    """(the pass skill's max-min receiver among the teammates the learner knows (TrackedPlayer), its max-min
    P(success)), or (None, 0.0)."""
    from il_skills.skills import passing
    mates = [t for t in passing.candidates(wm) if t.unum is not None]     # the play-out needs who receives
    if not mates or wm.ball is None or not wm.kickable():
        return None, 0.0
    return runtime.best_pass(wm, skills['pass'], mates, passing.known(wm.opponents))


def prepare(cfg, rng, B: int, skills, situations: list[Situation] | None = None):
    """B configurations (new ones, or these B situations placed again) placed and warmed up: (arena,
    situations, features (B, len(FEATURES)), receivers (B,) player index or -1 where the configuration is skipped)."""
    arena = Arena(B, 1 + N_MATES, N_OPPS, seed=int(rng.integers(2 ** 31)), noise=NoiseConfig())
    sits = [sample_situation(rng, arena.params, cfg) for _ in range(B)] if situations is None else situations
    place(arena, sits, rng)
    warm_up(arena, cfg.warmup)
    feats = np.zeros((B, len(runtime.FEATURES)), np.float32)
    receivers = np.full(B, -1)
    for b in range(B):
        wm = arena.models[b][LEARNER]
        r, success = receiver_of(wm, skills)
        if r is None:
            continue
        receivers[b] = arena.unums.index(r.unum)      # left unums come first: the player index
        feats[b] = runtime.features(wm, skills['dribble'], success, r)
    return arena, sits, feats, receivers


# ---------------------------------------------------------------------------------------------------------
# play-outs

def fork_worlds(arena: Arena, worlds: list[int]) -> Arena:
    from il_skills.training.passing import fork_worlds as fork
    return fork(arena, worlds)


def play_out(arena: Arena, decisions: np.ndarray, receivers: np.ndarray, skills, horizon: int,
             support: str = 'hold', watch_radius: float = WATCH_RADIUS) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Play world b out with decisions[b] (DRIBBLE / PASS to player index receivers[b]) as the module
    docstring says. Returns (distance gained (B,), cycles (B,), end (B,) str: 'lost', 'out', 'limit').

    Teammates without the ball stand still, without looking, until the ball (ground truth) first comes within
    watch_radius m of them; from then on they watch and `support` (saves the time of world models nobody
    needs; their models catch up when they start watching). The owner, the receiver and the opponents
    always watch."""
    B, P = arena.batch, arena.n_players
    w = arena.sim.world
    n_left = w.n_left
    kd = arena.params.kickable_distance
    half_l = arena.params.field.pitch_length / 2
    half_w = arena.params.field.pitch_width / 2
    x0 = w.ball_pos[:, 0].astype(np.float64).copy()
    owner = np.where(decisions == PASS, receivers, LEARNER)
    pending = decisions == PASS                  # the receiver has not had the ball yet: it intercepts
    watching = np.zeros((B, P), bool)
    watching[:, n_left:] = True
    watching[np.arange(B), owner] = True
    watching[:, LEARNER] = True
    ended = np.zeros(B, bool)
    end = np.array(['limit'] * B, dtype=object)
    cycles = np.full(B, horizon)
    x_end = np.zeros(B)
    # one intercept object per player of every world: it keeps its plan between cycles
    icpt = [[copy.copy(skills['intercept']) for _ in range(P)] for _ in range(B)]
    sk_pass, sk_drib, sk_ant = skills['pass'], skills['dribble'], skills['anticipate']

    def cmd(skill, wm, args=None):
        try:
            return skill.act(wm, args or {})
        except base.SkillError:
            return base.hold(wm)

    for t in range(horizon):
        live = np.flatnonzero(~ended)
        if len(live) == 0:
            break
        if t > 0:
            arena.observe({int(b): list(np.flatnonzero(watching[b])) for b in live})
        cmds = {}
        for b in live:
            models = arena.models[b]
            o = owner[b]
            for p in range(P):
                wm = models[p]
                if not watching[b, p]:
                    cmds[(b, p)] = None
                elif p >= n_left:
                    cmds[(b, p)] = cmd(icpt[b][p], wm)
                elif t == 0 and p == LEARNER:            # the decision
                    if decisions[b] == PASS:
                        cmds[(b, p)] = cmd(sk_pass, wm, {'target': arena.unums[receivers[b]]})
                    else:
                        cmds[(b, p)] = cmd(sk_drib, wm)
                elif p == o:
                    cmds[(b, p)] = cmd(icpt[b][p], wm) if pending[b] else cmd(sk_drib, wm)
                elif support == 'anticipate':
                    cmds[(b, p)] = cmd(sk_ant, wm, {'passer': arena.unums[o]})
                else:
                    cmds[(b, p)] = base.hold(wm)
        arena.step(cmds)
        # ground truth after the step: who has the ball, is it still in play
        d = np.linalg.norm(w.pos - w.ball_pos[:, None, :], axis=-1)            # (B, P)
        watching |= d <= watch_radius
        dm = d[:, :n_left].copy()
        if t < PASS_LOCKOUT:
            dm[decisions == PASS, LEARNER] = np.inf
        near_mate = dm.argmin(axis=1)
        got_m = dm[np.arange(B), near_mate] <= kd
        got_o = d[:, n_left:].min(axis=1) <= kd
        out = (np.abs(w.ball_pos[:, 0]) > half_l) | (np.abs(w.ball_pos[:, 1]) > half_w) | (
            w.play_mode != PLAY_MODE['play_on'])
        take = ~ended & got_m & ~got_o
        owner[take] = near_mate[take]
        pending[take] = False
        watching[take, near_mate[take]] = True
        stop = ~ended & (got_o | out)
        end[stop & got_o] = 'lost'
        end[stop & ~got_o] = 'out'
        cycles[stop] = t + 1
        x_end[stop] = w.ball_pos[stop, 0]
        ended |= stop
        if ended.all():
            break
    x_end[~ended] = w.ball_pos[~ended, 0]
    return x_end - x0, cycles, end


def decisions_for(decision: int, receivers: np.ndarray) -> np.ndarray:
    """Every configuration takes `decision`; a skipped one (no receiver) dribbles (its score is not used)."""
    return np.where(receivers >= 0, decision, DRIBBLE)


def label_batch(cfg, rng, B: int, skills, repeats: int | None = None,
                situations: list[Situation] | None = None) -> dict:
    """B configurations, each played out both ways `repeats` times on copies. Every decision is played in a
    copy of the whole warmed-up batch of its own (repeats copies of each world, with noise of their own), in
    which every configuration takes that decision: the noise a world gets depends on what the other worlds of
    its simulator do (kick and turn noise are drawn for the players that kick or turn), so this is what makes
    a decision's scores exactly those of re-running the batch from scratch with that decision.
    situations: B configurations to place again instead of new ones.
    Returns, for the n configurations not skipped: x (n, len(FEATURES)), gain / cycles / end (n, repeats, 2) with
    [.., 0] dribble and [.., 1] pass, their situations; and the count skipped."""
    K = cfg.repeats if repeats is None else int(repeats)
    arena, sits, feats, receivers = prepare(cfg, rng, B, skills, situations)
    keep = np.flatnonzero(receivers >= 0)
    n = len(keep)
    gain, cycles = np.zeros((n, K, 2)), np.zeros((n, K, 2), int)
    end = np.empty((n, K, 2), object)
    if n:
        for d in (DRIBBLE, PASS):
            twin = fork_worlds(arena, [b for b in range(B) for _ in range(K)])
            g, c, e = play_out(twin, np.repeat(decisions_for(d, receivers), K), np.repeat(receivers, K), skills,
                               cfg.horizon, cfg.support)
            gain[..., d] = g.reshape(B, K)[keep]
            cycles[..., d] = c.reshape(B, K)[keep]
            end[..., d] = e.reshape(B, K)[keep]
    return {'x': feats[keep], 'gain': gain, 'cycles': cycles, 'end': end, 'situations': [sits[b] for b in keep],
            'skipped': B - n}


def play_outs(cfg, rng, skills) -> dict:
    """generate() for the training set, through the cfg.data file when one is named (see Config.data)."""
    import json
    key = json.dumps({'features': list(runtime.FEATURES), 'skills': describe_skills(cfg.lower_dir),
                      **{k: str(getattr(cfg, k)) for k in SCENARIO}}, sort_keys=True)
    path = Path(cfg.data) if cfg.data else None
    if path is not None and path.is_file():
        with np.load(path, allow_pickle=False) as f:
            if str(f['key']) == key:
                print(f'dribble-pass: reusing the play-outs in {path}', flush=True)
                return {'x': f['x'], 'gain': f['gain'], 'cycles': f['cycles'], 'end': f['end'].astype(object),
                        'skipped': int(f['skipped']), 'reused': paths.shown(path)}
        print(f'dribble-pass: {path} holds other play-outs: playing out again', flush=True)
    data = generate(cfg, rng, skills, cfg.configurations)
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(path, key=key, x=data['x'], gain=data['gain'], cycles=data['cycles'],
                            end=data['end'].astype(str), skipped=data['skipped'])
    return data


def rewards(gain: np.ndarray, cycles: np.ndarray, time_cost: float) -> np.ndarray:
    return gain - time_cost * cycles


def generate(cfg, rng, skills, configurations: int, desc: str = 'dribble-pass play-outs',
             situations: list[Situation] | None = None) -> dict:
    """label_batch over `configurations` new configurations, or over the first `configurations` of these
    situations placed again."""
    parts = []
    bar = progress(configurations, desc)
    done = 0
    while done < configurations:
        B = min(cfg.batch, configurations - done)
        parts.append(label_batch(cfg, rng, B, skills,
                                 situations=None if situations is None else situations[done:done + B]))
        done += B
        bar.update(B)
    bar.close()
    out = {k: np.concatenate([p[k] for p in parts]) for k in ('x', 'gain', 'cycles', 'end')}
    out['situations'] = [sit for p in parts for sit in p['situations']]
    out['skipped'] = sum(p['skipped'] for p in parts)
    return out


# ---------------------------------------------------------------------------------------------------------
# training


def label_stats(data: dict, time_cost: float, tie_margin: float = 0.0, tie_z: float = 0.0) -> dict:
    """Per configuration: the mean reward of each decision over its repeats (n, 2), their standard errors
    (n, 2; 0 with one repeat), the margin pass - dribble, the target (1: pass better) and the mask of the
    configurations kept: not a statistical tie (|margin| >= tie_z x (SE pass + SE dribble)) and not a
    near-tie (|margin| >= tie_margin)."""
    r_each = rewards(data['gain'], data['cycles'], time_cost)                # (n, K, 2)
    K = r_each.shape[1]
    r = r_each.mean(axis=1)
    se = r_each.std(axis=1, ddof=1) / math.sqrt(K) if K > 1 else np.zeros_like(r)
    margin = r[:, PASS] - r[:, DRIBBLE]
    keep = (np.abs(margin) >= tie_margin) & (np.abs(margin) >= tie_z * se.sum(axis=1)) & (margin != 0)
    return {'reward': r, 'reward_each': r_each, 'se': se, 'margin': margin, 'y': (margin > 0).astype(np.float32),
            'keep': keep}


def replay_agreement(r_each: np.ndarray) -> float | None:
    """How often two play-outs (repeats) of the same configuration agree on the better decision."""
    K = r_each.shape[1]
    if K < 2 or len(r_each) == 0:
        return None
    sign = r_each[..., PASS] > r_each[..., DRIBBLE]
    return float(np.mean([(sign[:, i] == sign[:, j]).mean() for i in range(K) for j in range(i + 1, K)]))


def split_half_agreement(r_each: np.ndarray, keep: np.ndarray) -> float | None:
    """Among the kept configurations: how often the label from the first half of the repeats agrees with the
    label from the second half (two independent labellings of half the play-outs each)."""
    K = r_each.shape[1]
    if K < 2 or not keep.any():
        return None
    d = r_each[keep, :, PASS] - r_each[keep, :, DRIBBLE]
    h = K // 2
    return float(((d[:, :h].mean(axis=1) > 0) == (d[:, h:2 * h].mean(axis=1) > 0)).mean())


def relabel_agreement(first: dict, again: dict, cfg, choice: np.ndarray | None = None) -> dict:
    """How often the configurations of `first`, placed again and labelled with noise of their own (`again`:
    the others' faces and view phases, every world model, the play-outs' noise; everything the learner's
    inputs could show is the same), get the same label. If each label is the placement's own flipped with
    probability q by what no input shows, two labellings agree with probability 1 - 2q(1 - q), so even a
    choice that knew the placement exactly would disagree with these labels about
    q = (1 - sqrt(2 x agreement - 1)) / 2 of the time.

    - `agreement` / `error_floor`: over the configurations kept (not a tie, not skipped) both times. These are
      the clearer cases (a configuration near a tie is often a tie in one of the two labellings), so this
      floor is low for the labels a choice is scored on, which are kept once;
    - `agreement_kept_first` / `error_floor_upper`: the labels of first's kept configurations against the
      sign of again's margin, ties included: again's labels are then noisier than first's kept ones, so the
      q this implies lies between first's error and again's: an estimate of the floor from above;
    - `choice_error`: where the choice's labels for first's configurations are given, how often they differ
      from first's labels over the configurations kept both times (to set beside `error_floor`)."""
    L1 = label_stats(first, cfg.time_cost, cfg.tie_margin, cfg.tie_z)
    L2 = label_stats(again, cfg.time_cost, cfg.tie_margin, cfg.tie_z)
    row = {id(sit): i for i, sit in enumerate(again['situations'])}
    placed = [(i, row[id(sit)]) for i, sit in enumerate(first['situations']) if id(sit) in row and L1['keep'][i]]
    both = [(i, j) for i, j in placed if L2['keep'][j]]
    signed = [(i, j) for i, j in placed if L2['margin'][j] != 0]

    def floor(agreement: float) -> float:
        return round((1.0 - math.sqrt(max(2.0 * agreement - 1.0, 0.0))) / 2.0, 4)
    out = {'compared': len(both), 'agreement': None, 'error_floor': None, 'choice_error': None,
           'kept_first': len(signed), 'agreement_kept_first': None, 'error_floor_upper': None}
    if both:
        i, j = np.array(both).T
        agreement = float((L1['y'][i] == L2['y'][j]).mean())
        out.update(agreement=round(agreement, 4), error_floor=floor(agreement))
        if choice is not None:
            out['choice_error'] = round(float((np.asarray(choice)[i] != L1['y'][i]).mean()), 4)
    if signed:
        i, j = np.array(signed).T
        agreement = float((L1['y'][i] == (L2['margin'][j] > 0)).mean())
        out.update(agreement_kept_first=round(agreement, 4), error_floor_upper=floor(agreement))
    return out


def train(cfg: Config) -> dict:
    writable_dir(cfg.out)
    if cfg.data:
        writable_dir(Path(cfg.data).parent, 'data')
    rng = seed_everything(cfg.seed)
    skills = load_skills(cfg.lower_dir)
    t0 = time.time()
    data = play_outs(cfg, rng, skills)
    t_data = time.time() - t0
    L = label_stats(data, cfg.time_cost, cfg.tie_margin, cfg.tie_z)
    keep = L['keep']
    x, y = data['x'][keep], L['y'][keep]
    meta = dict(runtime.META, name=NAME, config=config_json(cfg), skills=describe_skills(cfg.lower_dir),
                recreate='il train dribble-pass', time_cost=cfg.time_cost, tie_margin=cfg.tie_margin,
                tie_z=cfg.tie_z)
    t1 = time.time()
    net, curve = train_mlp(x, y[:, None], hidden=(cfg.hidden,) * cfg.layers, output='sigmoid',
                           epochs=cfg.epochs, lr=cfg.lr, batch_size=cfg.batch_size, seed=cfg.seed,
                           weight_decay=cfg.weight_decay, holdout=cfg.holdout, meta=meta, desc='train dribble-pass')
    t_train = time.time() - t1
    n_hold = int(round(len(x) * cfg.holdout))
    per_epoch = math.ceil((len(x) - n_hold) / cfg.batch_size)
    iterations = [e * per_epoch for e in curve['epoch']]
    net.meta['holdout_error'] = curve['holdout_error'][-1]
    net.save(cfg.out / f'{FILE}.npz')
    r = L['reward']
    best = int(np.argmin(curve['holdout_error']))
    hold = np.random.default_rng(cfg.seed).permutation(len(x))[:n_hold]     # train_mlp's held-out split
    wrong = (net(x[hold])[:, 0] >= runtime.THRESHOLD) != (y[hold] > 0.5)
    metrics = {
        'name': NAME, 'config': config_json(cfg), 'skills': describe_skills(cfg.lower_dir),
        'dataset': {
            'configurations': int(cfg.configurations), 'labelled': int(len(r)), 'skipped': int(data['skipped']),
            'ties_dropped': int((~keep).sum()), 'used': int(len(x)),
            'used_fraction': round(float(keep.mean()), 4) if len(keep) else None, 'holdout': n_hold,
            'tie_rule': f'dropped when |mean pass - mean dribble| < {cfg.tie_z} x (SE pass + SE dribble)'
                        + (f' or < {cfg.tie_margin} m' if cfg.tie_margin else ''),
            'mean_se': {'dribble': float(L['se'][:, DRIBBLE].mean()), 'pass': float(L['se'][:, PASS].mean())},
            'play_outs': int(data['gain'].size), 'repeats': int(data['gain'].shape[1]),
            'reused_from': data.get('reused'),
            'pass_better_rate': float(y.mean()) if len(y) else None,
            'replay_agreement': replay_agreement(L['reward_each']),
            'split_half_agreement': split_half_agreement(L['reward_each'], keep),
            'mean_reward': {'dribble': float(r[:, DRIBBLE].mean()), 'pass': float(r[:, PASS].mean())},
            'ends': {DECISIONS[k]: {e: int((data['end'][..., k] == e).sum()) for e in ('lost', 'out', 'limit')}
                     for k in (DRIBBLE, PASS)},
        },
        'holdout_error': curve['holdout_error'][-1], 'holdout_loss': curve['holdout_loss'][-1],
        'train_error': curve['train_error'][-1],
        'best_epoch_holdout_error': float(curve['holdout_error'][best]), 'best_iterations': iterations[best],
        'majority_error': float(min(y.mean(), 1 - y.mean())) if len(y) else None,
        'holdout_by_goal_direction': by_goal_direction(x[hold], y[hold], wrong),
        'holdout_by_label_clarity': by_label_clarity(clarity(L)[keep][hold], wrong),
        'holdout_error_weighted_by_margin': margin_weighted_error(L['margin'][keep][hold], wrong),
        'iterations': iterations[-1], 'paper': dict(PAPER),
        'data_seconds': round(t_data, 1), 'train_seconds': round(t_train, 1),
    }
    metrics['features'] = {'inputs': list(runtime.FEATURES), 'paper': list(runtime.PAPER_FEATURES),
                           'added': list(runtime.ADDED_FEATURES), 'added_why': runtime.META['added']}
    plot_curves(cfg.out / f'{FILE}.png', 'dribble vs pass BPNN: viewcone arcs + goal direction + added features',
                {'train loss': (iterations, curve['train_loss']),
                 'held-out loss': (iterations, curve['holdout_loss']),
                 'train error': (iterations, curve['train_error']),
                 'held-out error': (iterations, curve['holdout_error'])},
                'iterations (minibatch updates)', 'cross-entropy / error',
                reference={"paper: 5% error": PAPER['error'], 'majority error': metrics['majority_error'] or 0.0})
    if cfg.eval_episodes:
        t2 = time.time()
        metrics['evaluation'] = evaluate(cfg.seed + 1, cfg.eval_episodes, cfg.out, lower_dir=cfg.lower_dir)
        metrics['eval_seconds'] = round(time.time() - t2, 1)
    write_metrics(cfg.out / f'{FILE}.metrics.json', metrics)
    return metrics


def clarity(L: dict) -> np.ndarray:
    """Per configuration, how clearly its play-outs tell the better decision: |mean pass - mean dribble| /
    (SE pass + SE dribble), the quantity the tie rule compares with tie_z (inf where both SE are 0)."""
    se = L['se'].sum(axis=1)
    with np.errstate(divide='ignore', invalid='ignore'):
        return np.where(se > 0, np.abs(L['margin']) / se, np.inf)


def margin_weighted_error(margin: np.ndarray, wrong: np.ndarray) -> float | None:
    """The error with each configuration weighted by what a wrong choice there costs, |mean pass - mean
    dribble|: the share of the reward at stake between the two decisions that the choice gives away (a
    close call missed costs little, a clear one much)."""
    m = np.abs(margin)
    at_stake = m.sum()
    return round(float((m * wrong).sum() / at_stake), 4) if at_stake > 0 else None


def by_label_clarity(z: np.ndarray, wrong: np.ndarray) -> dict:
    """The error split by clarity(): count and the choice's error per bin. A label just past the tie rule is
    often the other decision's on a replay (the play-outs' noise), and the decisions' expected rewards differ
    little there; a clear one is the placement's own."""
    out = {}
    for lo, hi in ((0, 1), (1, 2), (2, 3), (3, 5), (5, math.inf)):
        s = (z >= lo) & (z < hi) if math.isfinite(hi) else z >= lo
        if s.any():
            out[f'{lo}-{hi}' if math.isfinite(hi) else f'{lo}+'] = {'n': int(s.sum()),
                                                                     'error': round(float(wrong[s].mean()), 3)}
    return out


def by_goal_direction(x: np.ndarray, y: np.ndarray, wrong: np.ndarray) -> dict:
    """The error split by |goal direction relative to the body| (degrees): count, pass-better rate, the net's
    error and the error of the bin's majority label (what the goal direction alone would give)."""
    g = np.degrees(np.arctan2(np.abs(x[:, 6]), x[:, 7]))
    out = {}
    for lo, hi in ((0, 30), (30, 60), (60, 90), (90, 120), (120, 181)):
        s = (g >= lo) & (g < hi)
        if s.any():
            p = float(y[s].mean())
            out[f'{lo}-{min(hi, 180)}'] = {'n': int(s.sum()), 'pass_better': round(p, 3),
                                           'error': round(float(wrong[s].mean()), 3),
                                           'majority_error': round(min(p, 1 - p), 3)}
    return out


# ---------------------------------------------------------------------------------------------------------
# evaluation

def _mean_ci(v: np.ndarray) -> dict:
    m, interval = mean_interval(v)
    return {'mean': round(m, 3), 'interval': [round(x, 3) for x in interval]}


def evaluate(seed: int, episodes: int | None = None, weights_dir: Path | None = None,
             lower_dir=None, batch: int = 100) -> dict:
    """Fresh configurations played out both ways (the trained config's scenario and repeats); the learned
    choice, always-dribble, always-pass and a random choice read off the same copies. weights_dir: where
    dribble_pass.npz is (default the shipped one); each basic skill comes from lower_dir (default: weights_dir)
    when it is there, else il_skills' shipped weights."""
    episodes = 300 if episodes is None else int(episodes)
    choice = runtime.load(weights_dir)
    trained = asdict(Config())
    trained.update({k: v for k, v in choice.net.meta.get('config', {}).items() if k in trained})
    lower_dir = evaluated_lower_dir(weights_dir, lower_dir)
    trained.update(out=Path(trained['out']), lower_dir=lower_dir)
    cfg = Config(**trained)
    skills = load_skills(lower_dir)
    # a stream of its own: a training run seeded `seed` draws its placements from default_rng(seed), which
    # would make `il eval --seed S` replay the first configurations of the run trained with seed S
    rng = np.random.default_rng([seed, EVAL_STREAM])
    pick_rng = np.random.default_rng(seed + 7919)
    data = generate(cfg, rng, skills, episodes, desc='eval dribble-pass')
    again = generate(cfg, rng, skills, len(data['situations']), situations=data['situations'],
                     desc='eval dribble-pass, the same placements again')
    x = data['x']
    n = len(x)
    L = label_stats(data, cfg.time_cost, cfg.tie_margin, cfg.tie_z)
    gain, cyc = data['gain'].mean(axis=1), data['cycles'].mean(axis=1)     # (n, 2) per configuration
    learned = (choice.p_pass_better(x) >= runtime.THRESHOLD).astype(int) if n else np.zeros(0, int)
    picks = {'learned': learned, 'dribble': np.zeros(n, int), 'pass': np.ones(n, int),
             'random': pick_rng.integers(0, 2, n), 'oracle': L['y'].astype(int)}
    rows = np.arange(n)
    out = {}
    for name, k in picks.items():
        out[name] = {'distance_gained': _mean_ci(gain[rows, k]), 'possession_cycles': _mean_ci(cyc[rows, k]),
                     'reward': _mean_ci(L['reward'][rows, k]), 'pass_rate': round(float(k.mean()), 3) if n else None}
    # paired (the same situations): learned minus each baseline, per configuration
    out['learned_minus'] = {name: {'distance_gained': _mean_ci(gain[rows, learned] - gain[rows, picks[name]]),
                                   'reward': _mean_ci(L['reward'][rows, learned] - L['reward'][rows, picks[name]])}
                            for name in ('dribble', 'pass', 'random')}
    keep = L['keep']
    wrong = learned[keep] != picks['oracle'][keep]
    err = float(wrong.mean()) if keep.any() else math.nan
    out.update({
        'holdout_error': choice.net.meta.get('holdout_error'),
        'eval_error': round(err, 4), 'eval_error_with_ties': round(float((learned != picks['oracle']).mean()), 4),
        'eval_labelled': int(keep.sum()), 'eval_used_fraction': round(float(keep.mean()), 4) if n else None,
        'eval_error_by_label_clarity': by_label_clarity(clarity(L)[keep], wrong),
        'eval_error_weighted_by_margin': margin_weighted_error(L['margin'][keep], wrong),
        'replay_agreement': replay_agreement(L['reward_each']),
        'relabel': relabel_agreement(data, again, cfg, learned),
        'paper': dict(PAPER), 'episodes': int(n), 'skipped': int(data['skipped']), 'seed': seed,
        'repeats': cfg.repeats, 'tie_z': cfg.tie_z, 'tie_margin': cfg.tie_margin,
    })
    return out
