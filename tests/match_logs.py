"""Reading match logs in tests: the ground truth per cycle, and where two logs first differ."""
import json
from pathlib import Path

from il_cli import render


def ground_truth(log: Path) -> list[dict]:
    """Every cycle's ground truth, play mode and score from a match log, without the layers' decisions."""
    return [render.ground_truth(json.loads(line)) for line in log.read_text().splitlines()]


def first_difference(a: list[dict], b: list[dict]) -> str | None:
    """None if both logs hold the same cycles with the same ground truth, else where they part."""
    for x, y in zip(a, b):
        if x != y:
            keys = [k for k in x if x[k] != y.get(k)]
            return f'cycle {x["cycle"]} differs in {keys}'
    if len(a) != len(b):
        return f'{len(a)} cycles against {len(b)}'
    return None
