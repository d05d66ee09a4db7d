"""`il train <policy>` and `il eval <policy>`: every learned policy's training and evaluation command.

Each policy's module (TRAINERS) provides, CleanRL-style, a `Config` dataclass of hyper-parameters (each
field documented by a comment on its line, offered here as --flag), `train(cfg) -> dict` (writes the weights,
a metrics JSON and a learning-curve PNG into cfg.out, shows a progress bar) and `evaluate(seed, episodes,
weights_dir) -> dict` (the comparison the issue asks for; --json prints it on one line, else `readable`
prints it as indented lines).
"""
from __future__ import annotations

import argparse
import dataclasses
import importlib
import json
import typing
from pathlib import Path

from .main import CliError, seed_flag

# policy name -> module with Config, train(cfg), evaluate(seed, episodes, weights_dir)
TRAINERS = {
    'intercept': 'il_skills.training.intercept',
    'shoot': 'il_skills.training.shoot',
    'pass': 'il_skills.training.passing',
    'dribble': 'il_skills.training.dribble',
    'anticipate': 'il_skills.training.anticipate',
    'dribble-pass': 'il_individual.training.dribble_pass',
    'captain': 'il_team.training.captain',
}


def _module(name: str):
    return importlib.import_module(TRAINERS[name])


def _flag_type(tp):
    tp = {'int': int, 'float': float, 'str': str, 'bool': bool, 'Path': Path}.get(tp, tp) if isinstance(tp, str) else tp
    if tp is bool:
        return _bool_flag
    return tp


def _bool_flag(text: str) -> bool:
    value = {'1': True, 'true': True, 'yes': True, 'on': True, '0': False, 'false': False, 'no': False,
             'off': False}.get(text.lower())
    if value is None:
        raise argparse.ArgumentTypeError(f'not true or false: {text!r}')
    return value


def add_parser(sub) -> None:
    t = sub.add_parser('train', help='train a learned policy (writes weights, metrics JSON, learning-curve PNG)')
    tsub = t.add_subparsers(dest='policy', required=True, metavar='POLICY')
    e = sub.add_parser('eval', help='evaluate a learned policy against its baselines')
    esub = e.add_subparsers(dest='policy', required=True, metavar='POLICY')
    for name in TRAINERS:
        # its flags come from the policy's Config, parsed in run_train (so that `il` imports a trainer only
        # for the policy it trains): add_help=False lets --help reach that parser
        tsub.add_parser(name, help=f'train {name}', add_help=False).set_defaults(run=run_train, policy=name)
        q = esub.add_parser(name, help=f'evaluate {name}')
        q.add_argument('--seed', type=seed_flag, default=0, help='seed of the situations evaluated (default 0)')
        q.add_argument('--episodes', type=int, default=None, help='situations to evaluate (default: the policy\'s)')
        q.add_argument('--weights-dir', type=Path, default=None, help='default: the shipped weights')
        q.add_argument('--json', action='store_true', help='print the result as one JSON line')
        q.set_defaults(run=run_eval, policy=name, episodes_flag='--episodes')
    # `il eval team --matches N`: the name for the captain's evaluation (matches = its episodes)
    q = esub.add_parser('team', help='evaluate the learned captain (same as `il eval captain`)')
    q.add_argument('--seed', type=seed_flag, default=0, help='seed of the matches (default 0)')
    q.add_argument('--matches', '--episodes', dest='episodes', type=int, default=None, metavar='N',
                   help='matches per captain (default: the policy\'s)')
    q.add_argument('--weights-dir', type=Path, default=None, help='default: the shipped weights')
    q.add_argument('--json', action='store_true', help='print the result as one JSON line')
    q.set_defaults(run=run_eval, policy='captain', episodes_flag='--matches')


def _config_parser(name: str, cfg_cls):
    p = argparse.ArgumentParser(prog=f'il train {name}', description=(cfg_cls.__doc__ or '').strip())
    hints = typing.get_type_hints(cfg_cls)
    for f in dataclasses.fields(cfg_cls):
        within, choices = f.metadata.get('within'), f.metadata.get('choices')
        allowed = f'; in {within}' if within else f'; one of {", ".join(choices)}' if choices else ''
        p.add_argument('--' + f.name.replace('_', '-'), type=_flag_type(hints[f.name]), default=f.default,
                       help=f.metadata.get('help', '') + f' (default {f.default}{allowed})')
    return p


def run_train(args) -> int:
    mod = _module(args.policy)
    from il_skills.training.common import ConfigError     # imported with the policy's module
    cfg_parser = _config_parser(args.policy, mod.Config)
    try:
        cfg = mod.Config(**vars(cfg_parser.parse_args(args.extra)))
        metrics = mod.train(cfg)
    except ConfigError as e:
        raise CliError(str(e)) from None
    print(json.dumps(metrics, sort_keys=True))
    return 0


def run_eval(args) -> int:
    if args.episodes is not None and args.episodes < 1:
        raise CliError(f'{args.episodes_flag} must be at least 1, got {args.episodes}')
    mod = _module(args.policy)
    from il_skills.training.common import ConfigError
    try:
        result = mod.evaluate(seed=args.seed, episodes=args.episodes, weights_dir=args.weights_dir)
    except ConfigError as e:                # the training settings stored in the weights file
        raise CliError(f'the weights of {args.policy} hold settings out of range: {e}') from None
    if args.json:
        print(json.dumps(result, sort_keys=True))
    else:
        print('\n'.join(readable(result)))
    return 0


def readable(result: dict, indent: int = 0) -> list[str]:
    """An evaluation's result as indented lines for a person (--json has it whole): a nested dict under its
    key, a mean with its interval as `mean [low, high]`, a list of more than 8 numbers (per-match figures)
    as its count and range."""
    lines, pad = [], ' ' * indent
    for key, value in result.items():
        if isinstance(value, dict) and set(value) == {'mean', 'interval'}:
            lo, hi = value['interval']
            lines.append(f'{pad}{key}: {value["mean"]} [{lo}, {hi}]')
        elif isinstance(value, dict) and value:
            lines.append(f'{pad}{key}:')
            lines.extend(readable(value, indent + 2))
        elif (isinstance(value, list) and len(value) > 8
              and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)):
            lines.append(f'{pad}{key}: {len(value)} values from {min(value)} to {max(value)}')
        else:
            lines.append(f'{pad}{key}: {value}')
    return lines
