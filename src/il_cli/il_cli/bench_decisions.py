"""How long a player's thinking takes a cycle: its individual strategy and the skill it runs, each timed on
its own, against its world-model update.

`il bench decisions` plays one n v n match on the simulator core (il_individual.training.play.TeamPlay with
the shipped weights: the left team's dribble-or-pass choice learned, the right team's scripted, both
half/half) and times, for every player every cycle, what its two nodes compute:

- its world-model update from the percept (the skill node's, every cycle whatever it does): the baseline;
  also on its own where the percept carries a visual (localisation from the flags seen, the players seen);
- its individual strategy's decision (the individual node's `Individual.decide`), per team (the teams'
  situations differ: the median is of where each team's players were, not of the choice alone);
- the learned dribble-or-pass net's choice, where the left team's aggressive players ask it;
- the command of the skill the decision chose (the skill node's `act`), per skill.

Target (the basic skills and the individual strategy issues): each under 1 ms, read on the 99th percentile
of its calls (`under_target`). Times are wall-clock
(time.perf_counter) in one process, so everything else this machine runs meanwhile shows up in the tails.
"""
from __future__ import annotations

import time
from collections import defaultdict

import numpy as np

TARGET_MS = 1.0
BASELINE = 'world model update'
VISUAL = 'world model update, with a visual'
CHOICE = 'dribble-or-pass net (learned)'


class _TimedChoice:
    """A dribble-or-pass choice that records how long each of its calls takes."""

    def __init__(self, choice, times: list):
        self.choice, self.times, self.name = choice, times, choice.name

    def choose(self, wm, pass_success: float, receiver):
        t = time.perf_counter()
        out = self.choice.choose(wm, pass_success, receiver)
        self.times.append(time.perf_counter() - t)
        return out


def measure(players: int = 11, cycles: int = 300, seed: int = 0, progress=None) -> dict:
    """Play `cycles` cycles of a `players` v `players` match and time every player's computations (see the
    module docstring). Returns {'rows': [{'what', 'calls', 'median_us', 'p99_us', 'max_us',
    'median_vs_baseline', 'under_target'}...], 'score', ...}, the baseline's rows first."""
    from il_individual.training.play import TeamPlay, TeamSpec
    from il_skills.training.arena import Arena

    arena = Arena(batch=1, n_left=players, n_right=players, seed=seed)
    play = TeamPlay(arena, TeamSpec('learned', seed=seed), TeamSpec('scripted', seed=seed + 1))
    times: dict[str, list[float]] = defaultdict(list)
    left = play.individual['left']
    left.choice = _TimedChoice(left.choice, times[CHOICE])
    decision_of = {side: f'individual decision, {side} ({spec.choice})' for side, spec in play.specs.items()}
    clock = time.perf_counter
    for cycle in range(cycles):
        for (b, p), percept in arena.percepts(play.players).items():
            t = clock()
            arena.models[b][p].update(percept, arena.last[b][p])
            took = clock() - t
            times[BASELINE].append(took)
            if percept.see is not None:
                times[VISUAL].append(took)
        commands = {}
        for p in play.players:
            t0 = clock()
            decision = play.decide(0, p)
            t1 = clock()
            commands[(0, p)] = play.act(0, p, decision)
            t2 = clock()
            times[decision_of[arena.sides[p]]].append(t1 - t0)
            times[f'skill {decision.skill}'].append(t2 - t1)
        arena.step(commands)
        if progress is not None and (cycle + 1) % 100 == 0:
            progress(cycle + 1, cycles)
    base = float(np.median(times[BASELINE]))
    rows = []
    for what, ts in sorted(times.items(), key=lambda kv: (kv[0] not in (BASELINE, VISUAL), kv[0])):
        if not ts:
            continue
        us = 1e6 * np.asarray(ts)
        rows.append({'what': what, 'calls': len(ts), 'median_us': round(float(np.median(us)), 1),
                     'p99_us': round(float(np.percentile(us, 99)), 1), 'max_us': round(float(us.max()), 1),
                     'median_vs_baseline': round(float(np.median(ts)) / base, 2),
                     'under_target': bool(np.percentile(us, 99) < 1e3 * TARGET_MS)})
    return {'players_per_side': players, 'cycles': cycles, 'seed': seed, 'target_ms': TARGET_MS,
            'baseline': BASELINE, 'score': [int(g) for g in arena.sim.world.score[0]], 'rows': rows}
