"""Trained policies as plain numpy: multilayer perceptrons and Q-tables loaded from .npz files.

Players run these at play time without torch (training exports them with il_skills.training.export). A
weights file holds the arrays plus a JSON `meta` entry: what it is, its input features, how it was trained,
and the command that re-creates it. A missing or corrupt file raises WeightsError naming the file and that
command, so a node stops at start-up with one clear line.
"""
from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

WEIGHTS_DIR = Path(__file__).resolve().parent / 'weights'
FORMAT = 1


class WeightsError(RuntimeError):
    """A weights file that is missing, unreadable, or not what it claims to be."""


def default_path(name: str) -> Path:
    """The shipped weights of a policy, e.g. default_path('pass') -> .../weights/pass.npz."""
    return WEIGHTS_DIR / f'{name}.npz'


def recreate_hint(name: str) -> str:
    return f're-create it with `il train {name}` (or `./run il train {name}`)'


def load_arrays(path: Path, kind: str, name: str) -> tuple[dict[str, np.ndarray], dict]:
    """The arrays and meta of a weights file, checked to be of the expected kind ('mlp' or 'qtable')."""
    path = Path(path)
    if not path.is_file():
        raise WeightsError(f'weights file {path} not found; {recreate_hint(name)}')
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        meta = json.loads(str(arrays.pop('meta')))
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError) as e:
        raise WeightsError(f'weights file {path} is corrupt ({type(e).__name__}: {e}); {recreate_hint(name)}') from None
    if meta.get('format') != FORMAT or meta.get('kind') != kind:
        raise WeightsError(f'weights file {path} is a {meta.get("kind")!r} of format {meta.get("format")!r}, '
                           f'expected {kind!r} of format {FORMAT}; {recreate_hint(name)}')
    for k, a in arrays.items():
        if not np.isfinite(a).all():
            raise WeightsError(f'weights file {path} holds non-finite values in {k!r}; {recreate_hint(name)}')
    return arrays, meta


def save_arrays(path: Path, kind: str, arrays: dict[str, np.ndarray], meta: dict) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = {'format': FORMAT, 'kind': kind, **meta}
    np.savez_compressed(path, meta=np.array(json.dumps(meta, sort_keys=True)), **arrays)


ACTIVATIONS = {'tanh': np.tanh, 'relu': lambda x: np.maximum(x, 0.0)}
OUTPUTS = {
    'linear': lambda x: x,
    'sigmoid': lambda x: 1.0 / (1.0 + np.exp(-x)),
    'softmax': lambda x: (lambda e: e / e.sum(axis=-1, keepdims=True))(np.exp(x - x.max(axis=-1, keepdims=True))),
}


@dataclass
class MLP:
    """y = out(W_n ... act(W_1 ((x - mean) / std) + b_1) ... + b_n), in float32."""

    weights: list[np.ndarray]
    biases: list[np.ndarray]
    mean: np.ndarray
    std: np.ndarray
    activation: str
    output: str
    meta: dict

    @classmethod
    def load(cls, path: Path, name: str) -> 'MLP':
        arrays, meta = load_arrays(path, 'mlp', name)
        n = meta.get('layers', 0)
        try:
            ws = [arrays[f'W{i}'].astype(np.float32) for i in range(n)]
            bs = [arrays[f'b{i}'].astype(np.float32) for i in range(n)]
            net = cls(ws, bs, arrays['mean'].astype(np.float32), arrays['std'].astype(np.float32),
                      meta['activation'], meta['output'], meta)
            ok = n > 0 and all(w.shape[1] == b.shape[0] for w, b in zip(ws, bs)) and all(
                a.shape[1] == b.shape[0] for a, b in zip(ws, ws[1:])) and ws[0].shape[0] == net.mean.shape[0]
        except KeyError as e:
            raise WeightsError(f'weights file {path} lacks {e}; {recreate_hint(name)}') from None
        if not ok or net.activation not in ACTIVATIONS or net.output not in OUTPUTS:
            raise WeightsError(f'weights file {path} has inconsistent layer shapes or unknown activations; '
                               f'{recreate_hint(name)}')
        return net

    def save(self, path: Path) -> None:
        arrays = {'mean': self.mean, 'std': self.std}
        for i, (w, b) in enumerate(zip(self.weights, self.biases)):
            arrays[f'W{i}'], arrays[f'b{i}'] = w, b
        meta = dict(self.meta, layers=len(self.weights), activation=self.activation, output=self.output)
        save_arrays(path, 'mlp', arrays, meta)

    @property
    def n_inputs(self) -> int:
        return self.weights[0].shape[0]

    def __call__(self, x) -> np.ndarray:
        h = (np.asarray(x, np.float32) - self.mean) / self.std
        act = ACTIVATIONS[self.activation]
        for w, b in zip(self.weights[:-1], self.biases[:-1]):
            h = act(h @ w + b)
        return OUTPUTS[self.output](h @ self.weights[-1] + self.biases[-1])


@dataclass
class QTable:
    """A tabular Q-function: q[state, action], with the discretisation described in meta."""

    q: np.ndarray
    visits: np.ndarray
    meta: dict

    @classmethod
    def load(cls, path: Path, name: str) -> 'QTable':
        arrays, meta = load_arrays(path, 'qtable', name)
        try:
            table = cls(arrays['q'].astype(np.float32), arrays['visits'], meta)
        except KeyError as e:
            raise WeightsError(f'weights file {path} lacks {e}; {recreate_hint(name)}') from None
        if table.q.ndim != 2 or table.q.shape != table.visits.shape or (
                'states' in meta and table.q.shape[0] != meta['states']):
            raise WeightsError(f'weights file {path} has a Q-table of shape {table.q.shape} that does not match '
                               f'its meta; {recreate_hint(name)}')
        return table

    def save(self, path: Path) -> None:
        save_arrays(path, 'qtable', {'q': self.q, 'visits': self.visits},
                    dict(self.meta, states=int(self.q.shape[0]), actions=int(self.q.shape[1])))

    def best(self, state: int) -> int:
        return int(np.argmax(self.q[state]))
