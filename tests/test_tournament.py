"""`il tournament`: matches at once, each in a domain of its own that keeps its DDS ports out of the
ephemeral range, a results table that counts every match, and Ctrl-C or SIGTERM leaving no match behind."""
import json
import os
import re
import signal
import subprocess
import sys
import time

import pytest
from conftest import fresh_domain
from proctree import alive, descendants

from il_cli import tournament
from il_msgs_py import contract

pytestmark = [pytest.mark.node, pytest.mark.slow, pytest.mark.timeout(180)]


def test_two_matches_at_once_in_domains_of_their_own(tmp_path):
    own = fresh_domain()
    env = dict(os.environ, ROS_DOMAIN_ID=str(own), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    out = subprocess.run([sys.executable, '-m', 'il_cli.main', 'tournament', '--pairings', 'random:chase',
                          '--matches', '2', '--players', '1', '--half-time', '30', '--jobs', '2', '--json',
                          '--out', str(tmp_path)], env=env, capture_output=True, text=True, timeout=150)
    assert out.returncode == 0, out.stderr
    table = json.loads(out.stdout.strip().splitlines()[-1])
    row = table['random:chase']
    assert (row['matches'], row['played'], row['failed']) == (2, 2, 0)
    assert row['wins'] + row['draws'] + row['losses'] == 2
    assert row['not_reproducible'] == 0                             # each match is its seed's own
    domains = [int(d) for d in re.findall(r'on ROS_DOMAIN_ID=(\d+)', out.stderr)]
    # both started before either finished (--jobs 2), so they must differ, and neither is the tournament's own
    assert len(domains) == 2 and len(set(domains)) == 2, out.stderr
    assert own not in domains and set(domains) <= set(contract.SAFE_DOMAINS)
    for seed in (0, 1):
        assert (tmp_path / 'random-vs-chase' / f'seed{seed}.jsonl').stat().st_size > 0


def test_a_domain_that_a_match_of_this_host_is_on_is_not_taken(tmp_path):
    held, free, own = fresh_domain(), fresh_domain(), fresh_domain()
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    other = subprocess.Popen([sys.executable, '-m', 'il_cli.main', 'match', '--players', '1', '--half-time',
                              '100000', '--log', str(tmp_path / 'other.jsonl'), '--no-pictures'],
                             env=dict(env, ROS_DOMAIN_ID=str(held)),
                             text=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        for line in other.stdout:
            if 'cycles/s' in line:                  # in play
                break
        assert contract.domain_in_use(held) and not contract.domain_in_use(free)
        out = subprocess.run([sys.executable, '-m', 'il_cli.main', 'tournament', '--pairings', 'random:chase',
                              '--matches', '2', '--players', '1', '--half-time', '30', '--jobs', '1', '--json',
                              '--domains', f'{held},{free}', '--out', str(tmp_path / 't')],
                             env=dict(env, ROS_DOMAIN_ID=str(own)), capture_output=True, text=True, timeout=150)
        assert other.poll() is None                 # the match there played on
    finally:
        os.killpg(other.pid, signal.SIGINT)
        other.communicate(timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stderr.count(f'ROS_DOMAIN_ID={held} has DDS participants on this host: not taken') == 1, out.stderr
    assert re.findall(r'on ROS_DOMAIN_ID=(\d+)', out.stderr) == [str(free), str(free)], out.stderr
    row = json.loads(out.stdout.strip().splitlines()[-1])['random:chase']
    assert (row['played'], row['failed'], row['not_reproducible']) == (2, 0, 0)
    assert not contract.domain_in_use(held)         # il match stopped every node it started there


def test_a_match_that_finds_its_domain_held_all_the_same_is_played_on_the_next(tmp_path):
    # another match may start on a domain between the probe and il match's start: il match then exits with
    # EXIT_DOMAIN_TAKEN, having played nothing. Stand-ins for il match: exit so on `held`, else print a result.
    held, free = fresh_domain(), fresh_domain()
    match = (f'import os, sys; d = os.environ["ROS_DOMAIN_ID"]; '
             f'sys.exit({contract.EXIT_DOMAIN_TAKEN}) if d == "{held}" else print(\'{{"score": [2, 1]}}\')')
    jobs = [{'left': 'learned', 'right': 'random', 'seed': seed, 'argv': [sys.executable, '-c', match],
             'log': tmp_path / f'seed{seed}.jsonl', 'out': tmp_path / f'seed{seed}.out', 'left_weights': None,
             'right_weights': None} for seed in (0, 1)]
    progress = tmp_path / 'progress.txt'
    results = []
    with open(progress, 'w') as lines:
        tournament.play(jobs, [], results, 1, [str(held), str(free)], lines)
    said = progress.read_text()
    assert said.count(f'ROS_DOMAIN_ID={held} is held by another match') == 1, said
    assert re.findall(r'on ROS_DOMAIN_ID=(\d+)', said) == [str(held), str(free), str(free)], said
    assert [(r['seed'], r['score']) for r in results] == [(0, [2, 1]), (1, [2, 1])]


def test_no_match_is_started_when_every_domain_is_held(tmp_path):
    import socket

    from il_cli.main import CliError
    domain = fresh_domain()
    job = {'left': 'learned', 'right': 'random', 'seed': 0, 'argv': [sys.executable, '-c', 'raise SystemExit(9)'],
           'log': tmp_path / 'seed0.jsonl', 'out': tmp_path / 'seed0.out', 'left_weights': None,
           'right_weights': None}
    progress = tmp_path / 'progress.txt'
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as holder, open(progress, 'w') as lines:
        holder.bind(('127.0.0.1', contract.discovery_port(domain, 0)))
        with pytest.raises(CliError, match=f'every domain of --domains is held by another match or process '
                                           f'\\({domain}\\): 1 match\\(es\\) not played'):
            tournament.play([job], [], [], 1, [str(domain)], lines)
    assert 'started' not in progress.read_text() and not job['out'].exists()


@pytest.mark.parametrize('stop', [
    lambda pid: os.killpg(pid, signal.SIGINT),          # what the terminal does on Ctrl-C
    lambda pid: os.kill(pid, signal.SIGTERM),           # what a service manager or a job scheduler does
], ids=['ctrl-c', 'sigterm'])
def test_ctrl_c_or_sigterm_stops_the_running_match_and_every_node_it_started(tmp_path, stop):
    # started with SIGINT ignored, as a script's background job is (`il tournament ... &`): where Python then
    # installs no KeyboardInterrupt handler, il must still answer SIGINT (it ran both matches to the end); before
    # il answered SIGTERM as it does Ctrl-C, SIGTERM killed the tournament alone and left its match playing
    env = dict(os.environ, ROS_DOMAIN_ID=str(fresh_domain()), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    proc = subprocess.Popen([sys.executable, '-m', 'il_cli.main', 'tournament', '--pairings', 'random:chase',
                             '--matches', '2', '--players', '1', '--half-time', '3000', '--json',
                             '--out', str(tmp_path)], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    try:
        out = tmp_path / 'random-vs-chase' / 'seed0.out'
        deadline = time.monotonic() + 120
        while not (out.is_file() and 'all ' in out.read_text(errors='replace')):
            assert time.monotonic() < deadline and proc.poll() is None, 'the first match never came up'
            time.sleep(0.2)
        started = descendants(proc.pid)
        assert len(alive(started)) >= 6                # il match, the sim, 2 x (skills, individual), a captain...
        stop(proc.pid)
        stdout, stderr = proc.communicate(timeout=90)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 130, stderr
    assert 'interrupted: stopped 1 running match(es); 0 of 2 had finished' in stderr
    assert json.loads(stdout.strip().splitlines()[-1]) == {}       # the table of what had finished: nothing
    assert 'seed 1' not in stderr                                    # the second match never started
    time.sleep(0.5)
    assert alive(started) == set()


def test_the_result_is_read_from_the_match_output_even_after_a_failed_teardown_but_not_if_interrupted():
    from il_cli.tournament import match_result
    result = ('{"score": [2, 0], "cycles": 600, "log": "x.jsonl", "interrupted": false, "inputs_without_messages": {}, '
              '"waits_ran_out": {}}')
    assert match_result(f'cycle   598  half 2  play_on  score 2:0\n{result}\n')['score'] == [2, 0]
    # il match's watchdog ended a hang in ROS's teardown after the result: still played to the end
    assert match_result(f'{result}\nTimeout (0:00:20)!\nThread 0x7f29 (most recent call first):\n  File "x"\n')[
        'score'] == [2, 0]
    for unfinished in ('', 'waiting for nodes: 45/47 up\nil match: error: nodes not up after 120 s: [...]\n',
                       '{"score": [1]}', '{"score": "2:0"}', '{"score": [-1, 0]}', '{"cycles": 600}',
                       '{"score": [1, 0], "cycles": 310, "interrupted": true}'):
        assert match_result(unfinished) is None, unfinished


def test_the_table_counts_the_matches_that_are_not_their_seeds_own():
    from il_cli.tournament import table
    played = [{'left': 'a', 'right': 'b', 'seed': s, 'score': [1, 0], 'reproducible': s != 1} for s in range(3)]
    failed = {'left': 'a', 'right': 'b', 'seed': 3, 'score': None, 'reproducible': False}
    row = table(played + [failed])['a:b']
    assert (row['played'], row['failed'], row['not_reproducible']) == (3, 1, 1)


def test_the_table_names_the_folder_each_sides_learned_layers_came_from():
    from il_cli.tournament import table
    played = [{'left': 'a', 'right': 'b', 'seed': s, 'score': [1, 0], 'reproducible': True,
               'left_weights': 'my-stack', 'right_weights': None} for s in range(2)]
    row = table(played)['a:b']
    assert (row['left_weights'], row['right_weights']) == ('my-stack', None)


@pytest.mark.parametrize('matches, t', [(2, 12.706), (20, 2.093), (60, 2.021), (121, 1.980)])
def test_the_tables_interval_is_students_t_and_never_narrower_between_the_tabulated_ones(matches, t):
    # goal differences 0, 2, 0, 2, ...: mean 1; 59 degrees of freedom take the t of 40 (2.021), not of 60 (2.000)
    from il_cli.tournament import table
    played = [{'left': 'a', 'right': 'b', 'seed': s, 'score': [2 * (s % 2), 0], 'reproducible': True}
              for s in range(matches)]
    row = table(played)['a:b']
    diffs = [2 * (s % 2) for s in range(matches)]
    mean = sum(diffs) / matches
    sd = (sum((d - mean) ** 2 for d in diffs) / (matches - 1)) ** 0.5
    lo, hi = row['goal_diff_interval']
    assert row['goal_diff_mean'] == round(mean, 3)
    assert (hi - lo) / 2 == pytest.approx(t * sd / matches ** 0.5, abs=1e-3)


def test_every_match_of_a_tournament_is_played_with_its_group():
    from il_cli.main import build_parser
    from il_cli.tournament import matches
    for flags, group in (((), 'node'), (('--group', 'side'), 'side')):
        args = build_parser().parse_args(['tournament', '--matches', '2', '--players', '3', *flags])
        argvs = [job['argv'] for job in matches(args)]
        assert len(argvs) == 4 and all(argv[argv.index('--group') + 1] == group for argv in argvs)
