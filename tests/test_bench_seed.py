"""`il bench sim` and `il bench match` take --seed, as every command with randomness, and it reaches what runs."""
import subprocess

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
