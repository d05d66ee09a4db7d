"""`il bench sim` and `il bench match` take --seed, as every command with randomness, and it reaches what runs;
`il bench match` reads each match's figures from its simulator's log, and removes the match's folder."""
import json
import os
import subprocess
import sys

import pytest

from il_cli.main import main


class Started(Exception):
    pass


def test_bench_match_plays_every_match_with_its_seed(monkeypatch):
    started = []

    def popen(argv, **kw):
        started.append(argv)
        raise Started

    monkeypatch.setattr(subprocess, 'Popen', popen)
    with pytest.raises(Started):
        main(['bench', 'match', '--sizes', '1', '--cycles', '5', '--seed', '17'])
    argv = started[0]
    assert argv[argv.index('--seed') + 1] == '17'


def test_bench_match_plays_each_size_with_each_group_and_compares_its_speed_with_a_process_a_nodes(monkeypatch, capsys):
    from il_cli import bench
    played = []

    def measure(players, cycles, mode='sync', memory=False, seed=0, group='node'):
        played.append((players, mode, group, memory))
        # the reference loop takes 10 ms at the bench's start (below); while the matches play, 10 ms, but 15 ms
        # in the second side run and 25 ms in the memory run
        loop = 25.0 if memory else 15.0 if (players, group) == (2, 'side') else 10.0
        machine = {'stolen': 0.25 if memory else 0.0, 'outside': 0.125 if memory else 0.0, 'loop_ms': loop}
        machine = None if (players, group) == (1, 'side') else machine      # as a run too short to tell
        return {'players_per_side': players, 'mode': mode, 'group': group, 'processes': 3,
                'machine': machine,
                'cycles_per_s': {'node': 10.0, 'side': 25.0}[group], 'realtime_ratio': 1.0,
                'latency_median_ms': 1.0, 'latency_p99_ms': 2.0, 'late_fraction': 0.0, 'cpu_ms_per_cycle': 50.0,
                'cpu_bound_cycles_per_s': 40.0, 'cpu_ms_per_cycle_by_kind': None, 'rss_mb_max': {},
                'player_two_processes_rss_mb': 0, 'player_two_processes_union_mb': 0,
                'player_two_processes_pss_mb': 0}
    monkeypatch.setattr(bench, 'measure_match', measure)
    monkeypatch.setattr(bench, 'reference_loop_ms', lambda repeats=1: 10.0)
    assert main(['bench', 'match', '--sizes', '1,2', '--cycles', '5', '--groups', 'node,side']) == 0
    # the memory run measures the graph: a process a node
    assert played == [(1, 'sync', 'node', False), (1, 'sync', 'side', False), (2, 'sync', 'node', False),
                      (2, 'sync', 'side', False), (2, 'sync', 'node', True)]
    out = capsys.readouterr().out
    # a ratio of two runs that the machine ran at different speeds says so
    assert out.count("(x2.5 --group node's)") == 1 and '--group side ' in out
    assert out.count("(x2.5 --group node's; its reference loop x1.5 node's run's: the machine ran at another "
                     "speed, so this ratio is not the grouping's alone)") == 1
    # each run says how the machine ran beside it, against the bench's first run
    machine = [line.strip() for line in out.splitlines() if line.strip().startswith('machine: ')]
    assert len(machine) == 5
    assert machine[0] == ("machine: the reference loop 10.0 ms (median while it played; x1.00 the 10.0 ms at the "
                          "start), 0.0% of the cores' time stolen by the hypervisor, 0.0% busy outside the match")
    assert machine[1] == 'machine: the reference loop 10.0 ms at the start (no cycles played to measure beside)'
    assert machine[4] == ("machine: the reference loop 25.0 ms (median while it played; x2.50 the 10.0 ms at the "
                          "start), 25.0% of the cores' time stolen by the hypervisor, 12.5% busy outside the match")
    with pytest.raises(SystemExit):
        main(['bench', 'match', '--groups', 'node,team'])
    assert "expected a comma-separated list of node, player, side" in capsys.readouterr().err


def test_bench_match_repeated_compares_each_grouping_with_the_node_run_the_machine_ran_closest_in_speed_to(
        monkeypatch, capsys):
    from il_cli import bench
    # (group, repeat) -> cycles/s, reference loop ms: the machine runs at two thirds of its speed for the first
    # node run, at its speed for the others
    runs = {('node', 0): (5.0, 15.0), ('side', 0): (12.0, 10.0), ('node', 1): (10.0, 10.0), ('side', 1): (25.0, 10.0)}
    played = []

    def measure(players, cycles, mode='sync', memory=False, seed=0, group='node'):
        played.append(group)
        rate, loop = runs.get((group, played.count(group) - 1), (9.0, 10.0))
        return {'players_per_side': players, 'mode': mode, 'group': group, 'processes': 3, 'cycles_per_s': rate,
                'realtime_ratio': rate / 10, 'latency_median_ms': 1.0, 'latency_p99_ms': 2.0, 'late_fraction': 0.0,
                'cpu_ms_per_cycle': 50.0, 'cpu_bound_cycles_per_s': 40.0, 'cpu_ms_per_cycle_by_kind': None,
                'rss_mb_max': {}, 'player_two_processes_rss_mb': 0, 'player_two_processes_union_mb': 0,
                'player_two_processes_pss_mb': 0,
                'machine': {'stolen': 0.0, 'outside': 0.0, 'loop_ms': loop}}
    monkeypatch.setattr(bench, 'measure_match', measure)
    monkeypatch.setattr(bench, 'reference_loop_ms', lambda repeats=1: 10.0)
    assert main(['bench', 'match', '--sizes', '1', '--cycles', '5', '--groups', 'node,side', '--repeat', '2',
                 '--json']) == 0
    assert played == ['node', 'side', 'node', 'side', 'node']                # interleaved, then the memory run
    printed = json.loads(capsys.readouterr().out)
    results = printed['results']
    assert printed['reference_loop_ms_at_start'] == 10.0
    # the first side run has one node run to compare with, at another speed; the second, the one at its own
    assert len(results) == 5 and [(r['speed_against_node'], r['loop_against_node']) for r in results[:4]] == \
        [(None, None), (2.4, 0.67), (None, None), (2.5, 1.0)]


def test_bench_sim_seeds_the_worlds_and_commands_it_times(monkeypatch):
    from il_sim import bench
    seeds = []
    monkeypatch.setattr(bench, 'naive_rate', lambda n, percepts, seconds, seed: seeds.append(('naive', seed)) or 1.0)
    monkeypatch.setattr(bench, 'vector_rate',
                        lambda n, batch, percepts, seconds, seed: seeds.append(('vector', seed)) or 2.0)
    assert main(['bench', 'sim', '--batches', '1', '--seconds', '0.01', '--seed', '9']) == 0
    assert seeds and {s for _, s in seeds} == {9} and {k for k, _ in seeds} == {'naive', 'vector'}
    # and the seed decides the worlds: the same seed, the same positions and commands; another, others
    a, b, c = bench._setup(1, 2, 9), bench._setup(1, 2, 9), bench._setup(1, 2, 10)
    assert (a[0].world.pos == b[0].world.pos).all() and (a[1].arg1 == b[1].arg1).all()
    assert not (a[0].world.pos == c[0].world.pos).all()


# il match, stood in for: writes the simulator's log line where il match would, prints two progress lines
STAND_IN = """
import sys
from pathlib import Path
log = Path(sys.argv[sys.argv.index('--log') + 1])
logs = log.parent / (log.stem + '.run') / 'logs'
logs.mkdir(parents=True)
(logs / 'sim.log').write_text('sim: ran 5 cycles in 0.1 s: 50.0 cycles/s; percept-to-command latency median '
                              '1.0 ms, p99 2.0 ms; 20 commands, 1 late')
log.write_text('{}')
print('cycle     1', flush=True)
print('cycle     5', flush=True)
"""


def test_bench_match_reads_each_matchs_figures_and_leaves_no_folder_behind(monkeypatch):
    from il_cli import bench
    started = subprocess.Popen
    logs = []

    def popen(argv, **kw):
        logs.append(argv[argv.index('--log') + 1])
        return started([sys.executable, '-c', STAND_IN, *argv], **kw)
    monkeypatch.setattr(subprocess, 'Popen', popen)
    # a stand-in uses next to no CPU, and /proc counts it in ticks: none between the two progress lines
    monkeypatch.setattr(bench, '_cpu_seconds', lambda pids: 0.0)
    row = bench.measure_match(1, 5)
    assert (row['cycles_per_s'], row['latency_median_ms'], row['late_fraction']) == (50.0, 1.0, 0.05)
    assert logs and not os.path.exists(os.path.dirname(logs[0]))     # its log and run folder are gone
    assert row['cpu_ms_per_cycle_by_kind'] == {'il match': {'ms': 0.0, 'processes': 1}}
    assert row['cpu_ms_per_cycle'] == 0.0 and row['cpu_bound_cycles_per_s'] is None    # no bound to tell
