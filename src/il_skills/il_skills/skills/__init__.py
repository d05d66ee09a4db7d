"""The basic skills: each maps a world model (plus the request's arguments) to one body command a cycle.

A skill is an object with `name` and `act(wm, args) -> Command`, built once per player by its
`load(weights_dir)` factory (learned skills read their weights then, and fail with WeightsError if they
cannot). `registry(weights_dir)` builds them all; the skill node and the trainers use the same objects.
"""
from __future__ import annotations

from pathlib import Path

from .analytic import CatchBall, Clear, Mark, MoveTo
from .base import GoTo, Hold


def registry(weights_dir: Path | None = None) -> dict:
    """Every skill by name, the learned ones loaded from weights_dir (default: the shipped weights)."""
    from . import anticipate, dribble, intercept, passing, shoot
    skills = [Hold(), GoTo(), MoveTo(), Mark(), Clear(), CatchBall()]
    skills += [m.load(weights_dir) for m in (intercept, shoot, passing, dribble, anticipate)]
    return {s.name: s for s in skills}
