"""`il tournament`: matches at once, each in a domain of its own that keeps its DDS ports out of the
ephemeral range, and a results table that counts every match."""
import json
import os
import re
import subprocess
import sys

import pytest
from conftest import fresh_domain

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
    domains = [int(d) for d in re.findall(r'on ROS_DOMAIN_ID=(\d+)', out.stderr)]
    # both started before either finished (--jobs 2), so they must differ, and neither is the tournament's own
    assert len(domains) == 2 and len(set(domains)) == 2, out.stderr
    assert own not in domains and set(domains) <= set(contract.SAFE_DOMAINS)
    for seed in (0, 1):
        assert (tmp_path / 'random-vs-chase' / f'seed{seed}.jsonl').stat().st_size > 0


def test_the_score_is_read_from_the_match_output_even_after_a_failed_teardown():
    from il_cli.tournament import final_score
    result = '{"score": [2, 0], "cycles": 600, "log": "x.jsonl", "inputs_without_messages": {}}'
    assert final_score(f'cycle   598  half 2  play_on  score 2:0\n{result}\n') == [2, 0]
    # il match's watchdog ended a hang in ROS's teardown after the result: still played to the end
    assert final_score(f'{result}\nTimeout (0:00:20)!\nThread 0x7f29 (most recent call first):\n  File "x"\n') == [2, 0]
    for unfinished in ('', 'waiting for nodes: 45/47 up\nil match: error: nodes not up after 120 s: [...]\n',
                       '{"score": [1]}', '{"score": "2:0"}', '{"score": [-1, 0]}', '{"cycles": 600}'):
        assert final_score(unfinished) is None, unfinished
