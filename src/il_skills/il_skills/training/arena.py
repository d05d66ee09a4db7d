"""Where skills are trained and evaluated: a batch of simulated worlds in which chosen players act through
their own world models, exactly as in a match (percepts in, one command out per cycle).

The simulator core is used directly (training code of a layer may use it); the players' side is the same
WorldModel and skill code the nodes run.
"""
from __future__ import annotations

from typing import Callable

from il_msgs_py.messages import Command
from il_sim.core import vision
from il_sim.core.commands import set_command
from il_sim.core.params import NoiseConfig, ServerParams
from il_sim.core.physics import Actions
from il_sim.core.sim import Simulator
from il_sim.core.state import SIDE_NAMES

from ..world_model import WorldModel

# A policy maps (world index, player index, world model) to a Command, or None for "send nothing".
Policy = Callable[[int, int, WorldModel], Command | None]


class Arena:
    """B worlds of n_left v n_right, with a WorldModel for every player that is `observed`."""

    def __init__(self, batch: int, n_left: int, n_right: int, seed: int,
                 params: ServerParams | None = None, noise: NoiseConfig | None = None):
        self.sim = Simulator(batch=batch, n_left=n_left, n_right=n_right, params=params, noise=noise, seed=seed)
        self.params = self.sim.params
        w = self.sim.world
        self.sides = [SIDE_NAMES[s] for s in w.side]
        self.unums = [int(u) for u in w.unum]
        self.models: list[list[WorldModel]] = []
        self.last: list[list[Command | None]] = []
        self._visual = None
        self.reset_models()

    @property
    def batch(self) -> int:
        return self.sim.world.batch

    @property
    def n_players(self) -> int:
        return self.sim.world.n_players

    def reset_models(self) -> None:
        """Fresh world models for every player (after a scenario has placed everything)."""
        self.models = [[WorldModel(s, u, self.params) for s, u in zip(self.sides, self.unums)]
                       for _ in range(self.batch)]
        self.last = [[None] * self.n_players for _ in range(self.batch)]

    def percepts(self, players: list[int] | dict[int, list[int]], worlds=None) -> dict:
        """This cycle's percept of each given player index in each world (all, or `worlds`), or of a different
        set of players in each world (players: {world: player indices}): {(world, player): percept}. The
        visuals of the whole batch are computed either way (the same random draws whoever looks at them)."""
        sim = self.sim
        if not isinstance(players, dict):
            players = {b: players for b in (range(self.batch) if worlds is None else worlds)}
        self._visual = vision.compute_visual(sim.world, self.params, sim.noise, sim.vision_rng, sim.due,
                                             out=self._visual)
        body = vision.body_sense(sim.world, self.params)
        return vision.percept_messages(sim.world, self._visual, body, players)

    def observe(self, players: list[int] | dict[int, list[int]], worlds=None) -> None:
        """Update the world models of the given player indices (as for `percepts`) from this cycle's percepts."""
        for (b, p), percept in self.percepts(players, worlds).items():
            self.models[b][p].update(percept, self.last[b][p])

    def step(self, commands: dict[tuple[int, int], Command | None]):
        """One cycle: the given players' commands (world, player) -> Command; everyone else idles."""
        a = Actions.idle(self.batch, self.n_players)
        for (b, p), cmd in commands.items():
            self.last[b][p] = cmd
            if cmd is not None:
                set_command(a, b, p, cmd, self.params)
        return self.sim.step(a)

    def play(self, policies: dict[int, Policy], cycles: int, worlds=None, done=None) -> int:
        """Run the policies (player index -> policy) for up to `cycles` cycles, or until done(arena) is True
        for every world. Returns the number of cycles run."""
        worlds = list(range(self.batch)) if worlds is None else list(worlds)
        players = list(policies)
        for t in range(cycles):
            self.observe(players, worlds)
            if done is not None and done(self):
                return t
            cmds = {(b, p): policies[p](b, p, self.models[b][p]) for b in worlds for p in players}
            self.step(cmds)
        return cycles

    def fork(self, world: int, copies: int) -> 'Arena':
        """A new arena of `copies` copies of one world, models and all: the same situation, played out
        as many ways as there are copies."""
        import copy
        twin = copy.copy(self)
        twin.sim = self.sim.copy()
        twin.sim.world = self.sim.world.take([world] * copies)
        twin.sim.due = self.sim.due[[world] * copies]
        twin.models = [copy.deepcopy(self.models[world]) for _ in range(copies)]
        twin.last = [list(self.last[world]) for _ in range(copies)]
        twin._visual = None
        return twin
