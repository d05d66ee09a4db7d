"""Trained policies as plain numpy: multilayer perceptrons and Q-tables loaded from .npz files.

Players run these at play time without torch (training exports them with il_skills.training.export). A
weights file holds the arrays plus a JSON `meta` entry: what it is, its input features, how it was trained,
and the command that re-creates it. A missing or corrupt file raises WeightsError naming the file and that
command, so a node stops at start-up with one clear line. Loading checks what every net needs: numeric
arrays whose values are finite in float32 (the precision the nets compute in) and whose shapes chain, a
normalisation std above 0, and a meta object whose numbers are finite in float32. What a particular user
needs (its input and output sizes, the meta entries it reads) it declares to the net's `check`.
"""
from __future__ import annotations

import json
import math
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

WEIGHTS_DIR = Path(__file__).resolve().parent / 'weights'
FORMAT = 1
FLOAT32_MAX = float(np.finfo(np.float32).max)

# What np.load and json.loads raise on a damaged file: besides the obvious, zlib.error for damaged compressed
# data, NotImplementedError for a damaged compression method, RuntimeError for a member flagged encrypted and
# RecursionError (a RuntimeError) for absurdly nested JSON.
CORRUPT = (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile, zlib.error, NotImplementedError,
           RuntimeError)


class WeightsError(RuntimeError):
    """A weights file that is missing, unreadable, or not what it claims to be."""


def default_path(name: str) -> Path:
    """The shipped weights of a policy, e.g. default_path('pass') -> .../weights/pass.npz."""
    return WEIGHTS_DIR / f'{name}.npz'


def lower_file(lower_dir, filename: str, shipped_dir: Path) -> Path:
    """Where a training or evaluation reads a frozen lower layer's weights: lower_dir/filename when that file
    is there, else the shipped one. So a stack retrained bottom-up into one folder trains on itself, a folder
    holding one retrained layer trains on the shipped others, and the records name each file used."""
    if lower_dir:
        candidate = Path(lower_dir) / filename
        if candidate.is_file():
            return candidate
    return Path(shipped_dir) / filename


def recreate_hint(name: str) -> str:
    return f're-create it with `il train {name}` (or `./run il train {name}`)'


def _refused(path: Path | None, name: str, why: str) -> WeightsError:
    """The error for a policy's weights (path: None for weights built in memory), with how to re-create them."""
    source = f'weights file {path}' if path is not None else f'the {name} policy'
    return WeightsError(f'{source} {why}; {recreate_hint(name)}')


def _show(v) -> str:
    return repr(v) if len(repr(v)) <= 60 else repr(v)[:57] + '...'


def _unfit_number(meta) -> str | None:
    """Where a decoded JSON document has a number that is not finite in float32, and the number, or None.
    Iterative: a document nested as deeply as json.loads allows must not overflow the stack here."""
    todo = [('meta', meta)]
    while todo:
        where, v = todo.pop()
        if isinstance(v, dict):
            todo += [(f'{where}[{k!r}]', x) for k, x in v.items()]
        elif isinstance(v, list):
            todo += [(f'{where}[{i}]', x) for i, x in enumerate(v)]
        # a comparison, not float(v): it is False for NaN and exact for integers too large for a float
        elif isinstance(v, (int, float)) and not isinstance(v, bool) and not abs(v) <= FLOAT32_MAX:
            return f'{where} = {_show(v)}'
    return None


def load_arrays(path: Path, kind: str, name: str) -> tuple[dict[str, np.ndarray], dict]:
    """The arrays and meta of a weights file, checked to be of the expected kind ('mlp' or 'qtable'), its
    arrays numeric and finite in float32, its meta a JSON object whose numbers are."""
    path = Path(path)
    if not path.is_file():
        raise _refused(path, name, 'not found')
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        text = arrays.pop('meta')
        meta = json.loads(str(text)) if text.dtype.kind == 'U' and text.ndim == 0 else None
    except CORRUPT as e:
        raise _refused(path, name, f'is corrupt ({type(e).__name__}: {e})') from None
    if not isinstance(meta, dict):
        raise _refused(path, name, 'is corrupt (its meta is not a JSON object)')
    if meta.get('format') != FORMAT or meta.get('kind') != kind:
        raise _refused(path, name, f'is a {meta.get("kind")!r} of format {meta.get("format")!r}, expected '
                                   f'{kind!r} of format {FORMAT}')
    unfit = _unfit_number(meta)
    if unfit is not None:
        raise _refused(path, name, f'has a number that is not finite in float32: {unfit}')
    for k, a in arrays.items():
        if a.dtype.kind not in 'iuf':
            raise _refused(path, name, f'holds {a.dtype} values in {k!r}, expected numbers')
        with np.errstate(over='ignore'):       # the overflow is the error reported here
            finite = np.isfinite(a.astype(np.float32)).all()
        if not finite:
            raise _refused(path, name, f'holds values in {k!r} that are not finite in float32')
    return arrays, meta


def _nulled(v):
    """v with every non-finite float as None: JSON has no NaN and the loader refuses non-finite numbers, so
    a figure that could not be measured (a held-out error without a held-out set) is written as null."""
    if isinstance(v, dict):
        return {k: _nulled(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_nulled(x) for x in v]
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def save_arrays(path: Path, kind: str, arrays: dict[str, np.ndarray], meta: dict) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = _nulled({'format': FORMAT, 'kind': kind, **meta})
    np.savez_compressed(path, meta=np.array(json.dumps(meta, sort_keys=True, allow_nan=False)), **arrays)


@dataclass(frozen=True)
class Entry:
    """A meta entry that a net's user reads, declared to the net's `check`: one number (length None) or a
    list of `length` items, numbers or strings (kind float or str), where length is an int or the name of
    one of the net's sizes ('inputs' or 'outputs' of an MLP, 'states' or 'actions' of a Q-table); numbers
    above gt and at least ge where given; a list that passes rule's test where rule, a pair (what the test
    asks, the test), is given (an order or a symmetry the user reads the list by). With equals, the entry
    records a value its user computes with rather than reads (bin edges, feature names; as JSON has it, a list
    not a tuple): a file that records another was made for other code and would be misread. An entry may be
    absent (its user has a default) unless required."""

    length: int | str | None = None
    kind: type = float
    gt: float | None = None
    ge: float | None = None
    required: bool = False
    rule: tuple[str, Callable[[list], bool]] | None = None
    equals: object = None

    def _fits(self, v) -> bool:
        if self.kind is str:
            return isinstance(v, str)
        return isinstance(v, (int, float)) and not isinstance(v, bool) and (self.gt is None or v > self.gt) \
            and (self.ge is None or v >= self.ge)

    def _item(self) -> str:
        if self.kind is str:
            return 'a string'
        bounds = [f'{op} {v:g}' for op, v in (('>', self.gt), ('>=', self.ge)) if v is not None]
        return ' '.join(['a number'] + bounds)

    def problem(self, value, sizes: dict[str, int]) -> str | None:
        """What is wrong with value as such an entry, as it reads after the entry's name ("= 2, expected a
        list ..."), or None; sizes: the net's, by name."""
        if self.equals is not None:
            return None if value == self.equals else \
                f' = {_show(value)}, expected {_show(self.equals)}, the value this code computes with'
        if self.length is None:
            return None if self._fits(value) else f' = {_show(value)}, expected {self._item()}'
        n = sizes[self.length] if isinstance(self.length, str) else self.length
        if not isinstance(value, list) or len(value) != n:
            return f' = {_show(value)}, expected a list of {n} items, each {self._item()}'
        bad = next((i for i, v in enumerate(value) if not self._fits(v)), None)
        if bad is not None:
            return f'[{bad}] = {_show(value[bad])}, expected {self._item()}'
        return None if self.rule is None or self.rule[1](value) else f' = {_show(value)}, expected {self.rule[0]}'


def _check(path: Path | None, name: str, meta: dict, entries: dict[str, Entry] | None,
           sizes: dict[str, int]) -> None:
    for key, entry in (entries or {}).items():
        if key not in meta:
            if entry.required:
                raise _refused(path, name, f'lacks meta {key!r}')
            continue
        why = entry.problem(meta[key], sizes)
        if why is not None:
            raise _refused(path, name, f'has meta {key!r}{why}')


def _wanted(n: int | None) -> str:
    return 'any' if n is None else str(n)


ACTIVATIONS = {'tanh': np.tanh, 'relu': lambda x: np.maximum(x, 0.0)}
OUTPUTS = {
    'linear': lambda x: x,
    'sigmoid': lambda x: 1.0 / (1.0 + np.exp(-x)),
    'softmax': lambda x: (lambda e: e / e.sum(axis=-1, keepdims=True))(np.exp(x - x.max(axis=-1, keepdims=True))),
}


@dataclass
class MLP:
    """y = out(W_n ... act(W_1 ((x - mean) / std) + b_1) ... + b_n), in float32; path: the file it was
    loaded from (None when built in memory)."""

    weights: list[np.ndarray]
    biases: list[np.ndarray]
    mean: np.ndarray
    std: np.ndarray
    activation: str
    output: str
    meta: dict
    path: Path | None = None

    @classmethod
    def load(cls, path: Path, name: str) -> 'MLP':
        path = Path(path)
        arrays, meta = load_arrays(path, 'mlp', name)
        n = meta.get('layers')
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise _refused(path, name, f"has meta 'layers' = {_show(n)}, expected a positive integer")
        for key, known in (('activation', ACTIVATIONS), ('output', OUTPUTS)):
            if not isinstance(meta.get(key), str) or meta[key] not in known:
                raise _refused(path, name, f'has meta {key!r} = {_show(meta.get(key))}, expected one of '
                                           f'{sorted(known)}')
        names = ['mean', 'std'] + [f'{p}{i}' for i in range(n) for p in 'Wb']
        missing = [k for k in names if k not in arrays]
        if missing:
            raise _refused(path, name, f'lacks {", ".join(map(repr, missing))}')
        a = {k: arrays[k].astype(np.float32) for k in names}
        mean, std = a['mean'], a['std']
        if mean.ndim != 1 or mean.size == 0:
            raise _refused(path, name, f'has mean of shape {mean.shape}, expected (n,) with n >= 1')
        if std.shape != mean.shape:
            raise _refused(path, name, f'has std of shape {std.shape}, expected {mean.shape} as mean')
        if not (std > 0).all():
            raise _refused(path, name, 'has a normalisation std that is not above 0')
        width = mean.shape[0]              # each layer takes the previous one's outputs, the first the features
        for i in range(n):
            w, b = a[f'W{i}'], a[f'b{i}']
            if w.ndim != 2 or w.shape[0] != width or w.shape[1] == 0:
                raise _refused(path, name, f'has W{i} of shape {w.shape}, expected ({width}, n) with n >= 1')
            width = w.shape[1]
            if b.shape != (width,):
                raise _refused(path, name, f'has b{i} of shape {b.shape}, expected {(width,)}')
        return cls([a[f'W{i}'] for i in range(n)], [a[f'b{i}'] for i in range(n)], mean, std,
                   meta['activation'], meta['output'], meta, path)

    def check(self, name: str, inputs: int | None = None, outputs: int | None = None, output: str | None = None,
              meta: dict[str, Entry] | None = None) -> None:
        """WeightsError naming the file and `il train <name>` unless the net has these numbers of inputs and
        outputs and this output function (None: any), and its meta the entries its user reads (key -> Entry)."""
        if inputs not in (None, self.n_inputs) or outputs not in (None, self.n_outputs) \
                or output not in (None, self.output):
            raise _refused(self.path, name, f'has {self.n_inputs} inputs and {self.n_outputs} {self.output} '
                                            f'outputs, expected {_wanted(inputs)} inputs and {_wanted(outputs)} '
                                            f'{output + " " if output else ""}outputs')
        _check(self.path, name, self.meta, meta, {'inputs': self.n_inputs, 'outputs': self.n_outputs})

    def save(self, path: Path) -> None:
        arrays = {'mean': self.mean, 'std': self.std}
        for i, (w, b) in enumerate(zip(self.weights, self.biases)):
            arrays[f'W{i}'], arrays[f'b{i}'] = w, b
        meta = dict(self.meta, layers=len(self.weights), activation=self.activation, output=self.output)
        save_arrays(path, 'mlp', arrays, meta)

    @property
    def n_inputs(self) -> int:
        return self.weights[0].shape[0]

    @property
    def n_outputs(self) -> int:
        return self.weights[-1].shape[1]

    def __call__(self, x) -> np.ndarray:
        h = (np.asarray(x, np.float32) - self.mean) / self.std
        act = ACTIVATIONS[self.activation]
        for w, b in zip(self.weights[:-1], self.biases[:-1]):
            h = act(h @ w + b)
        return OUTPUTS[self.output](h @ self.weights[-1] + self.biases[-1])


@dataclass
class QTable:
    """A tabular Q-function: q[state, action], with the discretisation described in meta; visits: the count
    of updates per entry; path: the file it was loaded from (None when built in memory)."""

    q: np.ndarray
    visits: np.ndarray
    meta: dict
    path: Path | None = None

    @classmethod
    def load(cls, path: Path, name: str) -> 'QTable':
        path = Path(path)
        arrays, meta = load_arrays(path, 'qtable', name)
        missing = [k for k in ('q', 'visits') if k not in arrays]
        if missing:
            raise _refused(path, name, f'lacks {", ".join(map(repr, missing))}')
        q, visits = arrays['q'].astype(np.float32), arrays['visits']
        if q.ndim != 2 or 0 in q.shape:
            raise _refused(path, name, f'has a Q-table of shape {q.shape}, expected (states, actions), both >= 1')
        if visits.shape != q.shape or visits.dtype.kind not in 'iu' or (visits < 0).any():
            raise _refused(path, name, f'has visits of shape {visits.shape} ({visits.dtype}), expected counts '
                                       f"(integers >= 0) in the Q-table's shape {q.shape}")
        for key, n in (('states', q.shape[0]), ('actions', q.shape[1])):
            v = meta.get(key, n)
            if isinstance(v, bool) or not isinstance(v, int) or v != n:
                raise _refused(path, name, f'has a Q-table of shape {q.shape} that does not match its meta '
                                           f'{key!r} = {_show(meta[key])}')
        return cls(q, visits, meta, path)

    def check(self, name: str, states: int | None = None, actions: int | None = None,
              meta: dict[str, Entry] | None = None) -> None:
        """WeightsError naming the file and `il train <name>` unless the table has these numbers of states
        and actions (None: any), and its meta the entries its user reads (key -> Entry)."""
        if states not in (None, self.q.shape[0]) or actions not in (None, self.q.shape[1]):
            raise _refused(self.path, name, f'has a Q-table of shape {self.q.shape}, expected '
                                            f'({_wanted(states)}, {_wanted(actions)})')
        _check(self.path, name, self.meta, meta, {'states': self.q.shape[0], 'actions': self.q.shape[1]})

    def save(self, path: Path) -> None:
        save_arrays(path, 'qtable', {'q': self.q, 'visits': self.visits},
                    dict(self.meta, states=int(self.q.shape[0]), actions=int(self.q.shape[1])))

    def best(self, state: int) -> int:
        return int(np.argmax(self.q[state]))
