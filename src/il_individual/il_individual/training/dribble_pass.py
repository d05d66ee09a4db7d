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

What limits the error (measured for issue 4 on 600 configurations x 12 play-outs of each decision):

- label noise: one play-out's reward has a standard deviation of about 3.8 m (dribble) and 5.9 m (pass)
  within a configuration, so with 3 play-outs and a fixed 3 m tie margin a replayed configuration gave the
  other label about 1 time in 5 (replay agreement 0.78 between single play-outs). More play-outs and the
  standard-error tie rule make the labels reproducible (the metrics' split_half_agreement: how often the
  labels from two disjoint halves of the play-outs of a kept configuration agree). Common random numbers do
  not help with this simulator: it draws one random stream for the whole batch, consumed by whichever
  players kick or turn, so the two branches of a configuration lose step after the first different kick
  (their rewards correlated by 0.01 across repeats): the play-outs are independent draws, and more of them is
  what lowers the noise.
- the inputs: with clean labels (12 play-outs, |margin| >= 2 standard errors) the paper's inputs alone
  (arcs + goal direction) still gave about 17% cross-validated error (25% on all configurations): the
  viewcone says in which arc the closest player is and of which team, not how far away, while how far up the
  field the receiver stands decides most passes and how near the closest opponent is most dribbles. The
  added features (il_individual.dribble_pass) carry that.
- what is left with those 17 inputs (measured for issue 4 on 4000 fresh configurations, 5 play-outs each,
  with more inputs recorded beside them): about 10-11% held-out error, and not for want of inputs or of
  clean labels. Adding the learner's model of every player (position of each opponent and teammate), or even
  the ground truth (every position, the ball, the learner's body), leaves it at 10-12% with the same nets;
  the training error is as high (12-13%); the net's errors are not close calls (their mean |margin| is 8 m);
  the play-outs' own noise explains about 1% (the margin's standard error). The same placement warmed up
  twice, each time with noise of its own (faces, view phases, the world models), gives the same label 94% of
  the time (92% after a 12-cycle warm-up): a few per cent of the labels are set by what no input shows (what
  the other players have seen), and the rest is a function of the placement that nets of 16-64 hidden units
  do not learn from ~2400 examples (the larger ones overfit; 800 -> 1600 -> 2400 examples: 11.9 -> 10.7 ->
  10.4%, flattening).
- more configurations do not help with these 17 inputs (measured for issue 4: 9000 more play-outs, seeds
  10 and 11, with the shipped training's; one test set of 1500 kept configurations): 2300 / 4600 / 7567
  training examples give 14.9-16.7 / 15.1-15.6 / 14.6-15.5% test error with nets of 16 to 64 x 2 hidden
  units, whose training error itself stays about 12.5%; yet the labels are a function of the placement to
  within a few per cent (`il eval dribble-pass --seed 1 --episodes 1000`'s relabel: an error floor of 3.4%
  on the 612 configurations kept both times, on which the net errs 9.8%, and at most about 6.1% on the 749
  kept once, on which it errs 13.4%: see relabel_agreement).
- nor does the whole placement with 4x the data (measured for issue 4, ninth session: 9000 fresh
  configurations, seeds 20 and 21, 6815 kept, one test set of 1500; nets of 16 / 64 x 2 / 128 x 2 hidden
  units on 5315 training examples): the 17 inputs 12.8 / 14.1 / 17.0% test error, the ground-truth
  placement instead (29 numbers: the learner's x, y, body and the ball's angle, every teammate's and
  opponent's offset and distance, the max-min receiver first) 12.5 / 14.6 / 16.1%, both together 13.4 /
  15.6 / 16.7% (the larger nets fit their training set to 2-3% and overfit). With 2300 examples: 13.4-17.9,
  13.9-18.1 and 14.5-18.0%. So it is not what the inputs leave out either: nets of this kind do not learn
  the labels from some thousands of examples, whatever they are shown. Regressing the margin (pass - dribble
  reward, Huber loss) and passing where it is positive, instead of classifying, did not help either (the 17
  inputs, another test set of 1500: 14.1-14.2% against 14.3-14.7%; with the ties in the training set too,
  14.7-16.1%).
- nor is it the back-prop net: other learners on the same 5315 training examples and test set (tenth
  session; scikit-learn in a throw-away venv, not a dependency) err as much. Gradient-boosted trees: the 17
  inputs 11.9%, the placement 12.2%, both 12.0%; a random forest (500 trees): 11.9 / 12.9 / 11.7%; 15
  nearest neighbours (standardised): 14.1 / 13.7 / 12.7%. So about 12% is what some thousands of
  configurations teach any of these learners, against the labels' floor of 3.4-6.1%. Analytic "runway"
  inputs (how far the learner, and the max-min receiver, could dribble towards the goal before the nearest
  opponent could be there first, at dribble speeds 0.4-0.8 of an opponent's) did not lower it either (the
  boosted trees with them: 12.1-12.7%; those three numbers alone: 14.6-15.6%). And more data lowers it
  by about half a point a doubling: a random forest on both input sets errs 13.3 / 12.9 / 12.3 / 11.8% with
  660 / 1330 / 2650 / 5315 training examples (means of three draws), so at this rate 5% would take some
  2^14 times the data.
- why (eleventh session): a label changes when the other players move by less than a metre. The same
  1000 configurations (seeds 30, 31) placed again with every teammate and opponent moved by a normal offset
  of sigma per coordinate, the learner, its body and the ball kept: over the configurations kept both times
  the two labels disagree 7.0% of the time with sigma 0 (the relabel above), 8.4% with 0.25 m, 11.5% with
  0.5 m and 13.3% with 1 m (against the first labels with the second's ties signed: 13.1 / 15.4 / 16.9 /
  19.6%). So even the exact label of a configuration whose eight other players stand ~0.6 m away
  predicts this one's about as badly as the learners do, and examples that close together in a
  16-dimensional placement are out of reach. The learner's own model puts the other players a median
  0.17 / 0.38 / 0.56 m from where they are at 0-10 / 10-20 / 20-40 m (300 warmed-up configurations).
- nor do shorter play-outs help (eleventh session; 3000 configurations, seed 0, the shipped settings but
  `--horizon`): 10 and 20 cycles instead of 40 give 12.1 and 12.8% held-out error (boosted trees on the same
  inputs 11.9-13.0 and 11.8%), although at 10 cycles the labels are nearly noise-free (split-half agreement
  0.987). There the dribble's reward is what the inputs miss (cross-validated R^2 of boosted trees 0.22 for
  the dribble's 10-cycle reward, 0.86 for the pass's; 0.34-0.41 with the learner's own position, body and
  team-frame goal direction added, error 11.5%); the learner's model of the ball (0.5 m ahead, at rest in
  every configuration) adds nothing.
- what the 17 inputs missed (eleventh session): where the dribble goes. The dribble skill steps up to 90
  degrees either side of the goal direction, by its Q-table's greedy action in its own discretised state (in
  37% of configurations a sideways step of 90 degrees); a net cannot learn that argmax from a few thousand
  examples, but the learner can ask its own dribble skill. With the direction of that step (drib_cos,
  drib_sin) added, boosted trees explain R^2 0.97 of the dribble's 10-cycle reward instead of 0.22 (error
  5.6% instead of 11.8%), and at the shipped 40 cycles 0.72 instead of 0.38; the shipped net (16 hidden
  units, the same 3000 configurations) errs 9.8% held out instead of 13.0%, 9.6% instead of 13.4% on `il eval
  dribble-pass --seed 1 --episodes 1000`'s fresh ones (on seed 1's configurations,
  12.1% instead of 16.6%). Also adding the receiver's likely dribble step (the dribble skill's choice in the
  receiver's state, from the learner's model) gave 10.7% on seed 1 with 16 hidden units: not shipped, one
  seed, within the noise of the held-out split.
- what is left with the 19 inputs (twelfth session; three sets of 3000 configurations, seeds 0, 40 and 41,
  the shipped settings; a net of 16 hidden units trained on one set's kept configurations and tested on
  another's, every ordered pair, two net seeds): 11.0% (seed 0's held-out split, 9.8%, is a lucky one).
  More inputs of the same kind, each asked of the learner's own skills and model, move it by half a point at
  most: the dribble skill's Q-values in its state (the largest, and its gap to the next) 11.2%; a rollout of
  the dribble skill on the learner's model (steps of 0.6 m a cycle, the action chosen again every 5 cycles,
  the known opponents closing in at 0.9 m a cycle: how far it gets before one is within 1.2 m, and when)
  11.2%; the receiver's dribble step 10.7%, its Q-value 11.1%, its rollout after the pass's flight 11.2%,
  the pass's length 10.9%; all of these together 10.5%. Nor do other targets: labels softened by the
  play-outs' own uncertainty (P(margin > 0) from the means and standard errors), with or without the ties,
  10.8%; the ties signed and kept 10.7%; examples weighted by |margin| 10.9%; the mean of 5 nets 11.1%.
  Twice the examples (two sets, tested on the third) give 10.2 / 10.6 / 11.7% against 10.7 / 11.3 / 11.9%
  (16 hidden units; 32 about the same, 64 and 32 x 32 worse): half a point a doubling, as with 17 inputs.
- where the errors are (twelfth session; trained on seed 0's set, tested on seed 40's 2270 kept ones; the
  metrics' holdout_by_label_clarity and the evaluation's eval_error_by_label_clarity): by clarity, |margin|
  / (SE pass + SE dribble), the quantity the tie rule cuts at 1: 25.8% at 1-1.5, 20.0% at 1.5-2, 10.9% at
  2-3, 5.2% at 3-5, 3.3% from 5 up; by |margin|: 21% under 8 m, 9.3% at 8-16 m, 1.8% over 16 m; where the
  net is sure (P(pass better) under 0.1 or over 0.9: 69% of them) 3.7%. The errors are the close calls,
  whose labels a replay often turns and whose two decisions gain about as much. Across the three sets
  (every ordered pair, one net seed): 11.4% on the kept labels (clarity >= 1, 76% of those labelled), 7.1%
  on those of clarity >= 2 (55%), 4.9% on those of clarity >= 3 (39%); training on the clearer labels only
  does not help (11.2 / 7.0 / 4.9% with clarity >= 2 in training, 11.5 / 7.3 / 5.3% with >= 3).
- nor more play-outs per decision (twelfth session; 600 fresh configurations, seeds 50 and 51, 20 play-outs
  of each decision instead of 5; the shipped net): labelled from 5 of them (three disjoint fives), a kept
  configuration gets the 20 play-outs' label 99.5-100% of the time, so a kept label is not the play-outs'
  noise; the 5-play-out labels keep 74.5-76.8% and the net errs 9.3-10.7% on them, the 20-play-out labels
  keep 84.5% (fewer ties, the added ones close calls) and it errs 11.2%: 27.6% at clarity 1-2, 29.2% at
  2-3, 11.9% at 3-5, 1.6% from 5 up. What the net misses is what decides the close calls, not labels the
  play-outs got wrong (the relabel's disagreements come from the placement's other noise: faces, view
  phases, world models).
- nor longer play-outs (thirteenth session; two sets of 3000 configurations, seeds 0 and 40, the shipped
  settings but `--horizon 100`, at which 98% of the play-outs end as the paper's do, with an interception or
  the ball out, instead of 71% at 40 cycles): held-out 10.4 and 11.0%; trained on one set and tested on the
  other (both ways, two net seeds) 11.9%, against 11.0% for the same two seeds' sets at 40 cycles. The longer
  play-outs' labels are noisier (68.5% kept instead of 76%) and no easier where they are clear (clarity >= 2:
  7.3% on 67% of the kept, against 6.6% on 72%; >= 3: 4.7% on 43%, against 4.4% on 50%).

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

from il_sim.core.params import NoiseConfig
from il_sim.core.state import PLAY_MODE
from il_skills import nets as skill_nets
from il_skills.skills import base
from il_skills.training.arena import Arena
from il_skills.training.common import (Hyperparameters, config_json, hp, ordered, progress, seed_everything,
                                       writable_dir, write_metrics)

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
    skills_dir: str = hp('', "the basic skills' weights ('' = il_skills' shipped weights)")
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
                ordered(self, 'opp_min', 'opp_max')]


SCENARIO = ('seed', 'skills_dir', 'configurations', 'batch', 'warmup', 'horizon', 'repeats', 'support', 'x_min',
            'x_max', 'y_max', 'body_spread', 'view_spread', 'mates_in_view', 'opps_in_view', 'mate_min',
            'mate_max', 'opp_min', 'opp_max')      # the settings the play-outs depend on (the rest: the labels, the net)


# ---------------------------------------------------------------------------------------------------------
# the basic skills (frozen)

def _skills_dir(weights_dir) -> Path:
    return skill_nets.WEIGHTS_DIR if not weights_dir else Path(weights_dir)


def load_skills(weights_dir=None) -> dict:
    """The learned basic skills the scenario uses: intercept, pass, dribble, anticipate (each from
    weights_dir when its file is there, else from il_skills' shipped weights; WeightsError names the file)."""
    from il_skills.skills import anticipate, dribble, intercept, passing
    d = _skills_dir(weights_dir)
    out = {}
    for name, mod, file in (('intercept', intercept, 'intercept'), ('pass', passing, 'pass'),
                            ('dribble', dribble, 'dribble'), ('anticipate', anticipate, 'anticipate')):
        src = d if (d / f'{file}.npz').is_file() else skill_nets.WEIGHTS_DIR
        out[name] = mod.load(src)
    return out


def describe_skills(weights_dir=None) -> dict:
    import hashlib
    d = _skills_dir(weights_dir)
    out = {}
    for file in ('intercept', 'pass', 'dribble', 'anticipate'):
        p = d / f'{file}.npz' if (d / f'{file}.npz').is_file() else skill_nets.WEIGHTS_DIR / f'{file}.npz'
        out[file] = f'{p} (sha256 {hashlib.sha256(p.read_bytes()).hexdigest()[:12]})' if p.is_file() else 'missing'
    return out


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
    mates = [t for t in runtime.pass_candidates(wm) if t.unum is not None]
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
    key = json.dumps({'features': list(runtime.FEATURES), **{k: str(getattr(cfg, k)) for k in SCENARIO}},
                     sort_keys=True)
    path = Path(cfg.data) if cfg.data else None
    if path is not None and path.is_file():
        with np.load(path, allow_pickle=False) as f:
            if str(f['key']) == key:
                print(f'dribble-pass: reusing the play-outs in {path}', flush=True)
                return {'x': f['x'], 'gain': f['gain'], 'cycles': f['cycles'], 'end': f['end'].astype(object),
                        'skipped': int(f['skipped']), 'reused': str(path)}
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
    import torch
    from il_skills.training.common import plot_curves, train_mlp
    writable_dir(cfg.out)
    if cfg.data:
        writable_dir(Path(cfg.data).parent, 'data')
    torch.set_num_threads(1)
    rng = seed_everything(cfg.seed)
    skills = load_skills(cfg.skills_dir)
    t0 = time.time()
    data = play_outs(cfg, rng, skills)
    t_data = time.time() - t0
    L = label_stats(data, cfg.time_cost, cfg.tie_margin, cfg.tie_z)
    keep = L['keep']
    x, y = data['x'][keep], L['y'][keep]
    meta = dict(runtime.META, name=NAME, config=config_json(cfg), skills=describe_skills(cfg.skills_dir),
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
        'name': NAME, 'config': config_json(cfg), 'skills': describe_skills(cfg.skills_dir),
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
        metrics['evaluation'] = evaluate(cfg.seed + 1, cfg.eval_episodes, cfg.out, skills_dir=cfg.skills_dir)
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
    v = np.asarray(v, np.float64)
    n = len(v)
    m = float(v.mean()) if n else math.nan
    h = 1.96 * float(v.std(ddof=1)) / math.sqrt(n) if n > 1 else math.nan
    return {'mean': round(m, 3), 'interval': [round(m - h, 3), round(m + h, 3)]}


def evaluate(seed: int, episodes: int | None = None, weights_dir: Path | None = None,
             skills_dir=None, batch: int = 100) -> dict:
    """Fresh configurations played out both ways (the trained config's scenario and repeats); the learned
    choice, always-dribble, always-pass and a random choice read off the same copies. weights_dir: where
    dribble_pass.npz is (default the shipped one); the basic skills come from skills_dir, else weights_dir
    where it holds them, else the skills the net was trained with ('' = il_skills' shipped weights)."""
    episodes = 300 if episodes is None else int(episodes)
    choice = runtime.load(weights_dir)
    trained = asdict(Config())
    trained.update({k: v for k, v in choice.net.meta.get('config', {}).items() if k in trained})
    trained['out'] = Path(trained['out'])
    cfg = Config(**trained)
    if skills_dir is None:
        skills_dir = weights_dir if weights_dir is not None and any(
            (Path(weights_dir) / f'{f}.npz').is_file() for f in ('intercept', 'dribble')) else cfg.skills_dir
    skills = load_skills(skills_dir)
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
