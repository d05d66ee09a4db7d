"""`il report DIR`: one HTML page with every layer's learning curve and evaluation beside the paper's figures.

It collects what the training commands wrote next to the shipped weights (<name>.metrics.json and
<name>.png of every learned policy, and <name>.eval.json where an evaluation was saved there, its per-match
lists left out) and, when given, a tournament's --json table.
"""
from __future__ import annotations

import html
import json
import shutil
from pathlib import Path

from .main import CliError, output_folder

# The paper's figures, the floor to beat.
PAPER = {
    'pass': 'Table 1: net 276/329 = 83.9% successful passes, random choice 254/329 = 77.2% (+6.7 points).',
    'dribble': 'Figure 2: learning finished after about 400 epochs (max distance stops rising, min above 20).',
    'anticipate': 'The learned skill moved in an appropriate direction about 70% more often than random.',
    'dribble_pass': 'Figure 5: the net converged after 15,228 iterations to under 5% error.',
    'intercept': 'Learned by a net (after Stone and Veloso); no figure given.',
    'shoot': 'Learned by a net; no figure given.',
    'captain': 'Figures 6-7: the captain switches offensive / defensive / half-half; the team won 12:0 at '
               'RoboCup 1999 (McGill).',
}
LAYERS = (('basic skills', 'il_skills'), ('individual strategy', 'il_individual'), ('team strategy', 'il_team'))


def add_parser(sub) -> None:
    p = sub.add_parser('report', help="one HTML page of every layer's learning curves and evaluations")
    p.add_argument('out', type=Path, help='directory for index.html and the pictures')
    p.add_argument('--tournament', type=Path, default=None, help="a tournament's --json output to include")
    p.set_defaults(run=run)


def _weights_dirs():
    import importlib
    for layer, package in LAYERS:
        mod = importlib.import_module(package)
        yield layer, Path(mod.__file__).resolve().parent / 'weights'


def _summary(value):
    """value without its per-match lists (per_match_*: one number a match, hundreds of them)."""
    if isinstance(value, dict):
        return {k: _summary(v) for k, v in value.items() if not k.startswith('per_match')}
    return value


def _tournament(path: Path):
    """The tournament table of --tournament, read before any picture is copied."""
    try:
        return json.loads(path.read_text())
    except OSError as e:
        raise CliError(f'--tournament: cannot read {path}: {e.strerror or e}') from None
    except ValueError as e:         # not JSON, or not UTF-8
        raise CliError(f"--tournament: {path} is not JSON (il tournament --json's output): {e}") from None


def run(args) -> int:
    tournament = _tournament(args.tournament) if args.tournament else None
    out = output_folder(args.out, 'report folder')
    parts = ['<!doctype html><meta charset="utf-8"><title>il: inter-layer learning report</title>',
             '<style>body{font-family:sans-serif;max-width:1100px;margin:auto}pre{background:#f4f4f4;'
             'padding:8px;overflow:auto;font-size:12px}.paper{color:#555;font-style:italic}</style>',
             '<h1>il: every layer\'s learning and evaluation</h1>']
    found = 0
    for layer, directory in _weights_dirs():
        metrics = sorted(directory.glob('*.metrics.json')) if directory.is_dir() else []
        parts.append(f'<h2>{html.escape(layer)}</h2>')
        if not metrics:
            parts.append('<p>No trained policy found.</p>')
        for m in metrics:
            name = m.name[:-len('.metrics.json')]
            data = json.loads(m.read_text())
            found += 1
            parts.append(f'<h3>{html.escape(name)}</h3>')
            if name in PAPER:
                parts.append(f'<p class="paper">Paper: {html.escape(PAPER[name])}</p>')
            png = directory / f'{name}.png'
            if png.is_file():
                shutil.copy(png, out / f'{layer.split()[0]}-{name}.png')
                parts.append(f'<img src="{layer.split()[0]}-{name}.png" width="700">')
            shown = {k: v for k, v in data.items() if k in ('evaluation', 'holdout_error', 'holdout_by_label_clarity',
                                                             'epochs_to_stop', 'dataset', 'train_seconds', 'samples')}
            parts.append('<pre>' + html.escape(json.dumps(shown or data, indent=1, sort_keys=True)) + '</pre>')
            saved = directory / f'{name}.eval.json'
            if saved.is_file():
                parts.append(f'<h4>evaluation saved with the weights ({html.escape(saved.name)})</h4><pre>'
                             + html.escape(json.dumps(_summary(json.loads(saved.read_text())), indent=1,
                                                      sort_keys=True)) + '</pre>')
    if args.tournament:
        parts.append('<h2>tournament</h2><pre>' + html.escape(json.dumps(tournament, indent=1, sort_keys=True))
                     + '</pre>')
    (out / 'index.html').write_text('\n'.join(parts) + '\n')
    print(f'wrote {out / "index.html"} ({found} policies)')
    return 0
