"""Whole teams playing in a batch of simulated worlds: every player of a side runs its individual strategy
and its basic skills through its own world model, as the nodes do (without the one-cycle lag between the
individual node's request and the skill node's command). Used to train and evaluate the layers above the
skills, with everything below frozen.
"""
from __future__ import annotations

import random
from dataclasses import dataclass
from pathlib import Path

from il_msgs_py.messages import Command
from il_skills import nets
from il_skills.skills import registry
from il_skills.skills.base import SkillError, hold
from il_skills.training.arena import Arena

from .. import dribble_pass, formations
from ..strategy import Decision, Individual, make_choice


@dataclass
class TeamSpec:
    """How one side plays: its dribble-or-pass choice ('learned', 'scripted', 'random' or an object with
    `name` and `choose(wm, pass_success)`), its starting formation, and the folder its learned layers are
    read from (lower_dir: each file found there, the others shipped; il_skills.nets.lower_file)."""

    choice: object = 'scripted'
    formation: str = 'half_half'
    lower_dir: str = ''
    seed: int = 0
    randomize: bool = False           # the random team: random at every branch of the individual layer
    formations_dir: object = None


def choice_file(lower_dir='') -> Path:
    """The learned dribble-or-pass net a side plays with: lower_dir's when it is there, else the shipped one."""
    return nets.lower_file(lower_dir, f'{dribble_pass.FILE}.npz', dribble_pass.WEIGHTS_DIR)


def make_individual(spec: TeamSpec, side: str) -> Individual:
    rng = random.Random(spec.seed * 2 + (side == 'right'))
    skills = registry(spec.lower_dir, shipped_fallback=True)
    choice = (make_choice(spec.choice, choice_file(spec.lower_dir).parent, rng, skills['dribble'])
              if isinstance(spec.choice, str) else spec.choice)
    return Individual(choice, skills, rng, randomize=spec.randomize)


class TeamPlay:
    """Both sides of every world of an Arena, played by their individual strategies and skills."""

    def __init__(self, arena: Arena, left: TeamSpec, right: TeamSpec):
        self.arena = arena
        self.specs = {'left': left, 'right': right}
        self.individual = {side: make_individual(spec, side) for side, spec in self.specs.items()}
        self.formations = formations.load_dir(left.formations_dir)
        self.formation = [{'left': left.formation, 'right': right.formation} for _ in range(arena.batch)]
        self.players = list(range(arena.n_players))

    def set_formation(self, b: int, side: str, name: str) -> None:
        if name not in self.formations:
            raise formations.FormationError(f'unknown formation {name!r}')
        self.formation[b][side] = name

    def decide(self, b: int, p: int) -> Decision:
        """Player p of world b's individual strategy this cycle."""
        side = self.arena.sides[p]
        return self.individual[side].decide(self.arena.models[b][p], self.formations[self.formation[b][side]])

    def act(self, b: int, p: int, decision: Decision) -> Command:
        """The command of the skill the decision chose (hold where the skill cannot act)."""
        wm = self.arena.models[b][p]
        try:
            return self.individual[self.arena.sides[p]].skills[decision.skill].act(wm, decision.args)
        except SkillError:
            return hold(wm)

    def command(self, b: int, p: int) -> Command:
        """What player p of world b does this cycle: its individual strategy, then the chosen skill."""
        return self.act(b, p, self.decide(b, p))

    def step(self, worlds=None) -> None:
        worlds = range(self.arena.batch) if worlds is None else worlds
        self.arena.observe(self.players, worlds)
        self.arena.step({(b, p): self.command(b, p) for b in worlds for p in self.players})
