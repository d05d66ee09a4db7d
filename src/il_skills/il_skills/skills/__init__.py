"""The basic skills: each maps a world model (plus the request's arguments) to one body command a cycle.

A skill is an object with `name` and `act(wm, args) -> Command`, built once per player by its
`load(weights_dir)` factory (learned skills read their weights then, and fail with WeightsError if they
cannot). `registry(weights_dir)` builds them all; the skill node and the trainers use the same objects.
"""
from __future__ import annotations

from pathlib import Path

from ..nets import WEIGHTS_DIR, lower_file
from .analytic import CatchBall, Clear, Mark, MoveTo
from .base import GoTo, Hold

LEARNED = ('intercept', 'shoot', 'pass', 'dribble', 'anticipate')    # the skills with weights (<name>.npz)


def registry(weights_dir: Path | None = None, shipped_fallback: bool = False) -> dict:
    """Every skill by name, the learned ones loaded from weights_dir (default: the shipped weights). With
    shipped_fallback a learned skill whose file weights_dir lacks is the shipped one (nets.lower_file: how
    the trainings of the layers above read their frozen skills)."""
    from . import anticipate, dribble, intercept, passing, shoot
    learned = dict(zip(LEARNED, (intercept, shoot, passing, dribble, anticipate)))
    skills = [Hold(), GoTo(), MoveTo(), Mark(), Clear(), CatchBall()]
    if shipped_fallback:
        skills += [m.load(lower_file(weights_dir, f'{name}.npz', WEIGHTS_DIR).parent) for name, m in learned.items()]
    else:
        skills += [m.load(weights_dir) for m in learned.values()]
    return {s.name: s for s in skills}
