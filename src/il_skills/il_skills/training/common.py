"""What every skill's training shares: seeding, a progress bar, supervised MLP training with torch and its
export to the numpy MLP players run, and the outputs (weights, metrics JSON, learning-curve PNG). Only
train_mlp loads torch, when it is called: the Q-TD trainers, every `il eval` and a bad flag never pay for it
(~2.5 s and ~190 MB a process)."""
from __future__ import annotations

import json
import math
import random
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np
from tqdm import tqdm

from il_msgs_py import paths

from .. import nets
from ..nets import MLP


def config_json(cfg) -> dict:
    """A training Config as JSON-ready values (paths as il_msgs_py.paths.shown() writes them), for metrics and
    weights' meta."""
    return {k: (paths.shown(v) if isinstance(v, Path) else v) for k, v in asdict(cfg).items()}


def rounded(xs, digits: int = 4) -> list[float]:
    """A learning curve's values, rounded for the metrics JSON."""
    return [round(float(x), digits) for x in xs]


class ConfigError(ValueError):
    """A training Config with a hyper-parameter out of its range (every problem named in one message)."""


def hp(default, help: str, within: str | None = None, choices: tuple | None = None):
    """A hyper-parameter of a training Config: its default, a one-line doc (shown by `il train X --help`) and
    what it may be: `within`, an interval such as '[1, inf)', '(0, 1]' or '[0, 1)', or `choices`."""
    interval = None if within is None else Interval.parse(within)   # a typo in a Config fails at import
    return field(default=default, metadata={'help': help, 'within': within, 'interval': interval,
                                            'choices': choices})


def _named(name: str) -> str:
    """A hyper-parameter as a message names it: the field and its flag."""
    return f'{name} (--{name.replace("_", "-")})'


@dataclass(frozen=True)
class Interval:
    """A range of numbers in interval notation: '[' / ']' closed, '(' / ')' open, 'inf' unbounded."""

    low: float
    high: float
    low_open: bool
    high_open: bool

    @classmethod
    def parse(cls, text: str) -> 'Interval':
        t = text.strip()
        lo, sep, hi = t[1:-1].partition(',')
        if t[:1] not in '[(' or t[-1:] not in '])' or not sep:
            raise ValueError(f'not an interval: {text!r} (e.g. "[0, 1)")')
        return cls(float(lo), float(hi), t[0] == '(', t[-1] == ')')

    def __contains__(self, v) -> bool:
        above = v > self.low if self.low_open else v >= self.low
        below = v < self.high if self.high_open else v <= self.high
        return above and below


class Hyperparameters:
    """Base of the training Configs (dataclasses of hp() fields): a Config is checked as it is made, so that
    a bad flag or a bad value in code stops before any work with every problem named, not deep in a run.
    Every number must be finite and inside its field's `within`, every choice among its `choices`; a Config
    adds checks between fields in `relations` (each a message, or None where they hold)."""

    def __post_init__(self):
        problems = [p for f in fields(self) for p in self._field_problems(f, getattr(self, f.name))]
        problems += [p for p in self.relations() if p]
        if problems:
            raise ConfigError('; '.join(problems))

    @staticmethod
    def _field_problems(f, v) -> list[str]:
        name, interval, choices = _named(f.name), f.metadata.get('interval'), f.metadata.get('choices')
        if isinstance(v, float) and not math.isfinite(v):
            return [f'{name} must be a finite number, got {v}']
        if interval is not None and not isinstance(v, bool) and v not in interval:
            return [f'{name} must be in {f.metadata["within"]}, got {v}']
        if choices is not None and v not in choices:
            return [f'{name} must be one of {", ".join(map(str, choices))}, got {v!r}']
        return []

    def relations(self) -> list[str | None]:
        return []


def writable_dir(path, name: str = 'out') -> Path:
    """Create a run's output folder and prove it writable, at the very start of a training run: a folder that
    cannot be written is then a ConfigError naming its flag within a second, not a finished run lost at its
    end."""
    try:
        return paths.writable_folder(path)
    except OSError as e:
        raise ConfigError(f'{_named(name)}: cannot write into {path}: {e.strerror or e}') from None


LOWER_DIR_HELP = ("folder of the frozen lower layers' weights (an earlier `il train ... --out`): each file found "
                  "there is used, the others are the shipped ones; '' = every one shipped")


def evaluated_lower_dir(weights_dir, lower_dir=None) -> str:
    """The lower layers an evaluation runs: lower_dir when given, else those of the folder evaluated (weights_dir;
    None: the shipped ones), each file by nets.lower_file's rule."""
    return str(weights_dir or '') if lower_dir is None else str(lower_dir)


def learned_intercept(lower_dir=''):
    """(the learned intercept skill, 'learned intercept, <file's fingerprint>'), as the frozen opponents and
    goalies of the skill trainings run it: lower_dir's intercept.npz when it is there, else the shipped one
    (nets.lower_file); WeightsError naming the file when it is corrupt, never a stand-in."""
    from ..skills import intercept
    file = nets.lower_file(lower_dir, f'{intercept.NAME}.npz', nets.WEIGHTS_DIR)
    return intercept.load(file.parent), f'learned intercept, {paths.fingerprint(file)}'


def lower_dir_problem(cfg) -> str | None:
    """A relations() check: the Config's lower_dir, when given, is a folder (a typo would otherwise train on
    the shipped layers without a word)."""
    d = cfg.lower_dir
    return None if not d or Path(d).is_dir() else f'{_named("lower_dir")}: no such folder: {d}'


def number_list(cfg, name: str, kind=int, minimum=1) -> str | None:
    """A relations() check: field `name` is a comma-separated list of numbers of `kind`, each >= minimum."""
    text = str(getattr(cfg, name))
    try:
        values = [kind(v) for v in text.split(',') if v.strip()]
    except ValueError:
        values = []
    ok = values and all(math.isfinite(v) and v >= minimum for v in values)
    return None if ok else f'{name} must be comma-separated {kind.__name__}s of at least {minimum}, got {text!r}'


def ordered(cfg, low: str, high: str) -> str | None:
    """A relations() check: field `low` at most field `high` (a range given by its two ends)."""
    a, b = getattr(cfg, low), getattr(cfg, high)
    return None if a <= b else f'{low} ({a}) must not be above {high} ({b})'


def seed_everything(seed: int) -> np.random.Generator:
    random.seed(seed)
    return np.random.default_rng(seed)


def progress(total: int, desc: str):
    """A progress bar on stderr."""
    return tqdm(total=total, desc=desc, unit='it', dynamic_ncols=True, mininterval=0.5)


def train_mlp(x: np.ndarray, y: np.ndarray, *, hidden: tuple[int, ...], output: str, epochs: int, lr: float,
              batch_size: int, seed: int, weight_decay: float = 0.0, activation: str = 'tanh',
              holdout: float = 0.2, mask: np.ndarray | None = None, meta: dict | None = None,
              desc: str = 'train') -> tuple[MLP, dict]:
    """Fit an MLP by back-propagation (Adam). output 'sigmoid': y are 0/1 targets per output (binary
    cross-entropy, only where mask is 1); 'softmax': y are class indices (cross-entropy). Returns the numpy
    MLP and its learning curve: per epoch, training loss and held-out loss and error (misclassification)."""
    import torch
    torch.set_num_threads(1)     # nets this small gain nothing from a second thread, and the other core plays
    torch.manual_seed(seed)
    act = {'tanh': torch.nn.Tanh, 'relu': torch.nn.ReLU}[activation]
    rng = np.random.default_rng(seed)
    x = np.asarray(x, np.float32)
    n = len(x)
    order = rng.permutation(n)
    n_hold = int(round(n * holdout))
    hold, fit = order[:n_hold], order[n_hold:]
    mean = x[fit].mean(axis=0)
    std = x[fit].std(axis=0) + 1e-6
    sizes = (x.shape[1], *hidden, y.shape[1] if output == 'sigmoid' else int(y.max()) + 1)
    layers = []
    for i, (a, b) in enumerate(zip(sizes, sizes[1:])):
        layers.append(torch.nn.Linear(a, b))
        if i < len(sizes) - 2:
            layers.append(act())
    model = torch.nn.Sequential(*layers)
    opt = torch.optim.Adam(model.parameters(), lr=lr, weight_decay=weight_decay)
    xt = (torch.from_numpy(x) - torch.from_numpy(mean)) / torch.from_numpy(std)
    if output == 'sigmoid':
        yt = torch.from_numpy(np.asarray(y, np.float32))
        mt = torch.from_numpy(np.ones_like(y, np.float32) if mask is None else np.asarray(mask, np.float32))
    else:
        yt = torch.from_numpy(np.asarray(y, np.int64).reshape(-1))

    def loss_and_error(idx):
        z = model(xt[idx])
        if output == 'sigmoid':
            m = mt[idx]
            bce = torch.nn.functional.binary_cross_entropy_with_logits(z, yt[idx], reduction='none')
            loss = (bce * m).sum() / m.sum().clamp(min=1)
            err = (((z > 0).float() != yt[idx]).float() * m).sum() / m.sum().clamp(min=1)
        else:
            loss = torch.nn.functional.cross_entropy(z, yt[idx])
            err = (z.argmax(-1) != yt[idx]).float().mean()
        return loss, err

    curve = {'epoch': [], 'train_loss': [], 'holdout_loss': [], 'holdout_error': [], 'train_error': []}
    fit_t, hold_t = torch.from_numpy(fit), torch.from_numpy(hold)
    bar = progress(epochs, desc)
    for epoch in range(epochs):
        model.train()
        perm = fit_t[torch.randperm(len(fit_t))]
        total, count = 0.0, 0
        for k in range(0, len(perm), batch_size):
            idx = perm[k:k + batch_size]
            loss, _ = loss_and_error(idx)
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += loss.item() * len(idx)
            count += len(idx)
        model.eval()
        with torch.no_grad():
            hl, he = loss_and_error(hold_t) if n_hold else (torch.tensor(math.nan), torch.tensor(math.nan))
            _, te = loss_and_error(fit_t)
        curve['epoch'].append(epoch + 1)
        curve['train_loss'].append(total / max(count, 1))
        curve['holdout_loss'].append(float(hl))
        curve['holdout_error'].append(float(he))
        curve['train_error'].append(float(te))
        bar.set_postfix(loss=f'{total / max(count, 1):.4f}', holdout_err=f'{float(he):.3f}')
        bar.update(1)
    bar.close()
    linears = [m for m in model if isinstance(m, torch.nn.Linear)]
    net = MLP(weights=[l.weight.detach().numpy().T.copy() for l in linears],
              biases=[l.bias.detach().numpy().copy() for l in linears],
              mean=mean, std=std, activation=activation, output=output,
              meta=dict(meta or {}, samples=n, holdout=n_hold))
    return net, curve


def write_metrics(path: Path, metrics: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(metrics, indent=2, sort_keys=True) + '\n')


def plot_curves(path: Path, title: str, curves: dict[str, tuple[list, list]], xlabel: str, ylabel: str,
                reference: dict[str, float] | None = None) -> None:
    """A learning-curve PNG: each named (x, y) series, plus horizontal reference lines (e.g. the paper's)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(7, 4.2), dpi=110)
    for label, (xs, ys) in curves.items():
        ax.plot(xs, ys, label=label)
    for label, value in (reference or {}).items():
        ax.axhline(value, ls='--', lw=1, color='grey')
        ax.annotate(label, (ax.get_xlim()[0], value), fontsize=8, va='bottom', color='grey')
    ax.set_title(title)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def wilson(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95% Wilson score interval of a success rate."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (c - h, c + h)


# Student's t distribution's 0.975 quantile by degrees of freedom
T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262, 10: 2.228,
        11: 2.201, 12: 2.179, 13: 2.160, 14: 2.145, 15: 2.131, 16: 2.120, 17: 2.110, 18: 2.101, 19: 2.093,
        20: 2.086, 25: 2.060, 30: 2.042, 40: 2.021, 60: 2.000, 120: 1.980}


def mean_interval(values) -> tuple[float, list[float]]:
    """Mean and its 95% t interval ([mean, mean] for one value, NaN for none). Degrees of freedom between two
    tabulated ones take the t of the lower (the larger t: an interval never narrower than the true one)."""
    v = np.asarray(values, np.float64)
    m = float(v.mean()) if len(v) else math.nan
    if len(v) < 2:
        return m, [m, m]
    df = len(v) - 1
    t = T975[max(k for k in T975 if k <= df)]
    h = t * float(v.std(ddof=1)) / math.sqrt(len(v))
    return m, [m - h, m + h]
