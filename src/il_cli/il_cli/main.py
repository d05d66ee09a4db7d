"""`il`: the project's command line. Every command takes --seed where randomness is involved.

DDS discovery stays on this machine unless --discovery-range says otherwise: every process `il` starts
inherits ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a ROS_DOMAIN_ID of its own. Every command stops on
Ctrl-C (SIGINT), and on SIGTERM as on Ctrl-C, with exit code 130.
"""
from __future__ import annotations

import argparse
import os
import signal
import sys
from pathlib import Path

from il_msgs_py import contract
from il_msgs_py.paths import writable_folder

DISCOVERY_RANGES = ('LOCALHOST', 'SUBNET', 'OFF', 'SYSTEM_DEFAULT')


class CliError(Exception):
    """A user error: printed as one line, exit code 2 (or the class's exit_code), no traceback."""
    exit_code = 2


class DomainTaken(CliError):
    """Another match holds the ROS domain: il match played nothing (il tournament tries another domain)."""
    exit_code = contract.EXIT_DOMAIN_TAKEN


def output_folder(path, flag: str) -> Path:
    """A command's output folder, made and proven writable before its work starts (CliError naming the flag)."""
    try:
        return writable_folder(path)
    except OSError as e:
        raise CliError(f'{flag}: cannot write into {path}: {e.strerror or e}') from None


def seed_flag(text: str) -> int:
    """argparse type of every --seed: a non-negative integer (numpy's generators take no negative seed) that a
    ROS integer parameter holds (the nodes get it as one)."""
    try:
        seed = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'not an integer: {text!r}') from None
    if seed < 0:
        raise argparse.ArgumentTypeError(f'must be 0 or more, got {seed}')
    if seed > contract.MAX_SEED:
        raise argparse.ArgumentTypeError(f'must be at most 2^63 - 1, got {seed}')
    return seed


def int_list_flag(text: str) -> list[int]:
    """argparse type of a comma-separated list of integers (--cycles 100,200 / --batches 1,64)."""
    try:
        return [int(v) for v in text.split(',') if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f'not comma-separated integers: {text!r}') from None


def render_flag(text: str) -> Path:
    """argparse type of --render OUT (il match, il replay): a path whose last part can start the names of the
    files OUT.png and OUT.gif (not '', '.', '/' or '..'), checked before a match is played or a log is read."""
    out = Path(text)
    if out.name in ('', '..'):
        raise argparse.ArgumentTypeError(f'{text!r} names no file: OUT of OUT.png and OUT.gif, e.g. runs/pic')
    return out


def ros_environment(discovery_range: str | None) -> None:
    """Keep DDS on loopback by default and give this run a domain of its own."""
    if discovery_range is not None:
        os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = discovery_range
    else:
        os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    if 'ROS_DOMAIN_ID' not in os.environ:
        os.environ['ROS_DOMAIN_ID'] = str(contract.free_domain(os.getpid() % 100 + 1))
    os.environ.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    os.environ.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE', str(contract.FASTDDS_PROFILE))


def build_parser() -> argparse.ArgumentParser:
    from . import bench, match, replay, report, tournament, train
    parser = argparse.ArgumentParser(prog='il', description=__doc__.splitlines()[0])
    parser.add_argument('--discovery-range', choices=DISCOVERY_RANGES, default=None,
                        help='DDS discovery range for every process started (default LOCALHOST)')
    sub = parser.add_subparsers(dest='command', required=True, metavar='COMMAND')
    match.add_parser(sub)
    bench.add_parser(sub)
    train.add_parser(sub)
    replay.add_parser(sub)
    tournament.add_parser(sub)
    report.add_parser(sub)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra and args.command != 'train':
        parser.error(f'unrecognized arguments: {" ".join(extra)}')
    args.extra = extra
    ros_environment(args.discovery_range)
    # Ctrl-C (SIGINT) stops every command, also when a script started il in the background: the shell then has
    # SIGINT ignored and Python installs no KeyboardInterrupt handler. SIGTERM (a service manager's, a job
    # scheduler's) takes the same way out, so that il tournament and il bench stop the matches they started,
    # each in a session of its own, instead of dying without them. The nodes and il match answer both whatever
    # they inherit (node_main.init); il tournament, il train and the rest answer them here
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.default_int_handler)
    from il_individual.formations import FormationError
    from il_skills.nets import WeightsError
    try:
        return int(args.run(args) or 0)
    except (CliError, WeightsError, FormationError) as e:
        print(f'il {args.command}: error: {e}', file=sys.stderr)
        return getattr(e, 'exit_code', 2)
    except KeyboardInterrupt:          # il match and il tournament say what they stopped and return 130 themselves
        pass
    # said once the interrupted frames are gone, so that after any progress bar they held, which closes then
    print(f'il {args.command}: interrupted', file=sys.stderr)
    return 130


if __name__ == '__main__':
    # run as il_cli.main, not __main__, so that every module raises the same CliError class
    from il_cli.main import main as il_main
    sys.exit(il_main())
