"""Bad input refused: a fuzzer floods every topic the nodes subscribe to during a running match."""
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import fresh_domain

pytestmark = [pytest.mark.node, pytest.mark.slow, pytest.mark.timeout(300)]
HERE = Path(__file__).resolve().parent


def test_fuzzing_every_subscribed_topic_during_a_match(tmp_path):
    env = dict(os.environ, ROS_DOMAIN_ID=str(fresh_domain()), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    log = tmp_path / 'match.jsonl'
    match = subprocess.Popen([sys.executable, '-m', 'il_cli.main', 'match', '--players', '1', '--half-time', '1000',
                              '--seed', '2', '--log', str(log), '--json', '--no-pictures'], env=env, text=True,
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    lines = []
    while True:
        line = match.stdout.readline()
        assert line, ''.join(lines)
        lines.append(line)
        if line.startswith('all '):
            break
    topics = ['/clock=clock']
    for side in ('left', 'right'):
        topics += [f'/{side}/p1/percept=percept', f'/{side}/p1/skill=skill',
                   f'/{side}/p1/command=command', f'/{side}/strategy=strategy']
    fuzz = subprocess.run([sys.executable, str(HERE / 'fuzzer.py'), '8', *topics], env=env, capture_output=True,
                          text=True, timeout=120)
    assert fuzz.returncode == 0, fuzz.stderr
    sent = json.loads(fuzz.stdout.strip().splitlines()[-1])
    out, _ = match.communicate(timeout=240)
    out = ''.join(lines) + out
    assert match.returncode == 0, out
    assert 'exited with code' not in out                      # no node died
    # the result is valid: the score equals the goals in the log
    records = [json.loads(x) for x in log.read_text().splitlines()]
    result = json.loads(out.strip().splitlines()[-1])
    increments = sum(1 for a, b in zip(records, records[1:])
                     if (b['score_left'], b['score_right']) != (a['score_left'], a['score_right']))
    assert increments == sum(result['score']) and result['cycles'] == 2000
    # and the log lost no cycle to the flood: il match, which reads the command and strategy topics too, counts
    # what it refuses instead of writing a line for each (it once blocked on its full output pipe meanwhile)
    assert [r['cycle'] for r in records] == list(range(2001))
    m = re.search(r'il match ignored (\d+) malformed messages \(by topic and reason: (\{.*\})\)', out)
    assert m and int(m.group(1)) > 50, out[-2000:]
    reasons = eval(m.group(2))                                # noqa: S307 (il match's own line: a dict literal)
    assert {key.split(':')[0] for key in reasons} == {'command', 'strategy'}
    # every node counted what it refused, by reason
    rejected, accepted = {}, {}
    for node_log in (log.parent / 'match.run' / 'logs').glob('*.log'):
        text = node_log.read_text()
        for m in re.finditer(r"accepted (\{.*?\}); rejected \d+ by reason (\{.*?\})", text):
            for key, n in eval(m.group(2)).items():           # noqa: S307 (our own log line: a dict literal)
                topic = key.split(':')[0]
                rejected[topic] = rejected.get(topic, 0) + n
            for topic, n in eval(m.group(1)).items():         # noqa: S307
                accepted[topic] = accepted.get(topic, 0) + n
        if node_log.name == 'sim.log':
            m = re.search(r"(\d+) rejected (\{.*\})", text)
            assert m, text[-500:]
            rejected['command(sim)'] = int(m.group(1))
    print('\nmessages sent by the fuzzer per topic:', json.dumps(sent))
    print('rejected by the nodes per topic kind:', json.dumps(rejected))
    print('accepted by the nodes per topic kind:', json.dumps(accepted))
    for kind in ('percept', 'skill', 'strategy', 'command'):
        assert rejected.get(kind, 0) > 50, (kind, rejected)
    assert rejected['command(sim)'] > 50
