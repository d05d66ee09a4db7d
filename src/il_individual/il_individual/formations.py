"""Formations: a team strategy is a set of home areas, one circle per player (the paper's Figure 6).

A formation is a readable JSON file (see formations/*.json): a name, a description and, per uniform number
1..11, the centre (x, y) of the player's home area in the team frame (we attack +x) and its radius. A team of n
players uses the entries of uniform numbers 1..n. Files are checked when loaded; any error names the file and
the entry. A user adds a formation by dropping another file in a directory given to `load_dir`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from il_msgs_py.field import FIELD
from il_msgs_py.messages import MAX_STR_CHARS, load_json

BUILTIN_DIR = Path(__file__).resolve().parent / 'formations'
NAME_CHARS = set('abcdefghijklmnopqrstuvwxyz0123456789_-')
# a captain's player announces a new formation by `say` with the first this many characters of its name
# (il_individual.node.say_message: a say carries at most 10, one of them the 'F'): teammates tell the formations
# of one folder apart by them
ANNOUNCED_CHARS = 9


class FormationError(ValueError):
    """A formation file that cannot be used, with the reason."""


@dataclass(frozen=True)
class HomeArea:
    x: float
    y: float
    radius: float

    @property
    def offensive(self) -> bool:
        """An offensive player's home area lies in the opponents' half."""
        return self.x > 0.0

    def contains(self, x: float, y: float) -> bool:
        return math.hypot(x - self.x, y - self.y) <= self.radius


@dataclass(frozen=True)
class Formation:
    name: str
    description: str
    areas: tuple[HomeArea, ...]     # index unum - 1

    def home(self, unum: int) -> HomeArea:
        return self.areas[unum - 1]


def parse(doc, source: str) -> Formation:
    """A Formation from a decoded JSON document; FormationError naming `source` and the entry otherwise."""
    def fail(where, why):
        raise FormationError(f'{source}: {where}: {why}')
    if not isinstance(doc, dict):
        fail('top level', 'expected a JSON object')
    name = doc.get('name')
    if not isinstance(name, str) or not name or set(name) - NAME_CHARS:
        fail('name', f'expected a lower-case name of letters, digits, _ or -, got {name!r}')
    if len(name) > MAX_STR_CHARS:      # the decoder would refuse every TeamStrategy carrying it
        fail('name', f'longer than {MAX_STR_CHARS} characters, the limit of a name in a message')
    areas = doc.get('home_areas')
    if not isinstance(areas, list) or len(areas) != 11:
        fail('home_areas', f'expected a list of 11 home areas (uniform numbers 1..11), got '
             f'{len(areas) if isinstance(areas, list) else type(areas).__name__}')
    hx, hy = FIELD.pitch_length / 2, FIELD.pitch_width / 2
    out = []
    for i, a in enumerate(areas):
        where = f'home_areas[{i}]'
        if not isinstance(a, dict) or a.get('unum') != i + 1:
            fail(where, f'expected an object with "unum": {i + 1}')
        vals = []
        for key, lo, hi in (('x', -hx, hx), ('y', -hy, hy), ('radius', 0.5, 60.0)):
            v = a.get(key)
            # the comparison also refuses NaN and infinities, and holds for integers too large for a float
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not lo <= v <= hi:
                fail(f'{where}.{key}', f'expected a number in [{lo:g}, {hi:g}], got {repr(v)[:40]}')
            vals.append(float(v))
        out.append(HomeArea(*vals))
    return Formation(name=name, description=str(doc.get('description', '')), areas=tuple(out))


def load(path: Path) -> Formation:
    path = Path(path)
    try:
        doc = load_json(path.read_text())
    except OSError as e:
        raise FormationError(f'{path}: cannot read: {e.strerror}') from None
    except ValueError as e:
        raise FormationError(f'{path}: not valid JSON: {e}') from None
    formation = parse(doc, str(path))
    if formation.name != path.stem:
        raise FormationError(f'{path}: name {formation.name!r} differs from the file name {path.stem!r}')
    return formation


def load_dir(directory: Path | None = None) -> dict[str, Formation]:
    """Every formation file (*.json) of a directory, by name; the built-in ones by default. Two whose names
    start with the same ANNOUNCED_CHARS characters are a FormationError naming both files."""
    directory = Path(directory) if directory else BUILTIN_DIR
    found, announced = {}, {}       # name -> formation; the start of a name -> the file of that name
    for path in sorted(directory.glob('*.json')):
        formation = load(path)
        start = formation.name[:ANNOUNCED_CHARS]
        if start in announced:
            raise FormationError(f'{announced[start]} and {path}: both names start with {start!r}, all that a '
                                 f'player announcing its team\'s formation says of it (its first {ANNOUNCED_CHARS} '
                                 'characters): rename one')
        announced[start] = path
        found[formation.name] = formation
    if not found:
        raise FormationError(f'{directory}: no formation files (*.json)')
    return found
