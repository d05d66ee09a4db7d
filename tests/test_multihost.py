"""Multi-host play: the simulator on one host, each team on another (network namespaces joined by veth
links, tests/netns.py), DDS discovery widened only there. The match runs to the end and equals, cycle for
cycle, the single-host match with the same seed."""
import json
import os
import subprocess
import sys

import pytest
from conftest import fresh_domain, played
from match_logs import first_difference, ground_truth

pytestmark = [pytest.mark.node, pytest.mark.slow, pytest.mark.timeout(400)]
MATCH = ['--players', '3', '--half-time', '150', '--seed', '5', '--right', 'random', '--json']   # 1:0 on this seed


def link_bytes(hosts, host: str) -> int:
    """Bytes received and sent on a team host's link so far."""
    out = subprocess.run([*hosts.exec(host), 'cat', '/sys/class/net/net0/statistics/rx_bytes',
                          '/sys/class/net/net0/statistics/tx_bytes'], capture_output=True, text=True, check=True)
    return sum(int(x) for x in out.stdout.split())


def test_a_match_across_hosts_equals_the_single_host_match(tmp_path, hosts):
    il = [sys.executable, '-m', 'il_cli.main', 'match', *MATCH, '--no-pictures']
    single = subprocess.Popen([*il, '--log', str(tmp_path / 'single.jsonl')], text=True, stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, env=dict(os.environ, ROS_DOMAIN_ID=str(fresh_domain()),
                                                                  ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST'))
    multi = subprocess.Popen([*hosts.exec('sim'), *il, '--log', str(tmp_path / 'multi.jsonl'),
                              '--left-host', ' '.join(hosts.exec('left')),
                              '--right-host', ' '.join(hosts.exec('right'))],
                             text=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=hosts.env(fresh_domain()))
    procs = {'single host': single, 'three hosts': multi}
    outs = {name: proc.communicate(timeout=300)[0] for name, proc in procs.items()}    # both ended before a verdict
    results = {name: played(proc.returncode, outs[name]) for name, proc in procs.items()}
    crossed = {host: link_bytes(hosts, host) for host in ('left', 'right')}
    print(f'\n{json.dumps(results)}\nbytes over the links: {crossed}')
    assert results['single host']['cycles'] == 300 and sum(results['single host']['score']) > 0
    assert results['three hosts']['score'] == results['single host']['score']
    assert first_difference(ground_truth(tmp_path / 'single.jsonl'), ground_truth(tmp_path / 'multi.jsonl')) is None
    # every team process talked to the simulator over its link (3 players x 300 percepts at least)
    assert all(b > 3 * 300 * 500 for b in crossed.values()), crossed
