"""`il match` end to end: a short 3 v 3 match through the script, a layer swapped for an external node,
Ctrl-C leaving no process behind, a node killed mid-match, a match log that can no longer be written."""
import ast
import json
import os
import re
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import fresh_domain, played
from match_logs import first_difference, ground_truth
from proctree import alive, descendants
from weights_folders import contrary_captain, shipped_stack

pytestmark = [pytest.mark.node, pytest.mark.slow, pytest.mark.timeout(300)]
HERE = Path(__file__).resolve().parent


STARTED: list[subprocess.Popen] = []


def il(*args, env_domain, pictures=False, **kw):
    """`il match ARGS` on a domain of this test's own (each test here has different ones), drawing no picture
    unless asked to (drawing takes seconds a match)."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(env_domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    argv = [sys.executable, '-m', 'il_cli.main', 'match', *args, *(() if pictures else ('--no-pictures',))]
    proc = subprocess.Popen(argv, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True, **kw)
    STARTED.append(proc)
    return proc


@pytest.fixture(autouse=True)
def no_match_left_running():
    """A failed test must not leave its match running (its nodes would join the next test's domain)."""
    yield
    while STARTED:
        proc = STARTED.pop()
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)          # the match stops every node it started
            try:
                proc.communicate(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.communicate()


def node_pid(proc, module: str, namespace: str) -> int:
    """The PID of the match's node process running `module` in `namespace`."""
    def cmdline(p):
        return Path(f'/proc/{p}/cmdline').read_bytes()
    return next(p for p in descendants(proc.pid)
                if module.encode() in cmdline(p) and f'__ns:={namespace}'.encode() in cmdline(p))


def read_until(proc, needle: str, timeout: float = 120.0) -> list[str]:
    lines, end = [], time.monotonic() + timeout
    while time.monotonic() < end:
        line = proc.stdout.readline()
        if not line:
            break
        lines.append(line)
        if needle in line:
            return lines
    raise AssertionError(f'{needle!r} never printed:\n' + ''.join(lines))


def test_a_short_3v3_match_with_an_external_layer_keeps_the_rules(tmp_path):
    log = tmp_path / 'match.jsonl'
    external = f'cmd:{sys.executable} {HERE / "external_individual.py"} {{side}} {{unum}}'
    proc = il('--players', '3', '--half-time', '150', '--seed', '3', '--log', str(log), '--json',
              '--right-individual', external, env_domain=fresh_domain(), pictures=True)
    out, _ = proc.communicate(timeout=280)
    result = played(proc.returncode, out)
    assert result['cycles'] == 300 and result['log'] == str(log)
    assert result['inputs_without_messages'] == {}        # every node took every one of its inputs
    assert result['waits_ran_out'] == {}                  # and had every one in time: the seed's own match
    assert result['log_missing_cycles'] == 0
    records = [json.loads(line) for line in log.read_text().splitlines()]
    cycles = [r['cycle'] for r in records]
    assert cycles == sorted(cycles) and cycles[-1] == 300 and len(set(cycles)) == len(cycles)
    # the score equals the goals in the log: every change is +1 for one side, right after the ball crossed
    goals = [0, 0]
    for prev, cur in zip(records, records[1:]):
        dl, dr = cur['score_left'] - prev['score_left'], cur['score_right'] - prev['score_right']
        assert (dl, dr) in ((0, 0), (1, 0), (0, 1))
        if dl or dr:
            assert cur['play_mode'] == ('goal_l' if dl else 'goal_r')
            goals[0] += dl
            goals[1] += dr
    assert goals == result['score'] == [records[-1]['score_left'], records[-1]['score_right']]
    # every layer was at work: decisions of the learned left team, the external layer's requests on the right
    last = records[-1]['decisions']
    assert any(d.get('skill') for k, d in last.items() if k.startswith('left/'))
    assert all(d.get('command', 'absent') != 'absent' for k, d in last.items())
    assert 'all 15 nodes up' in out
    # each process's ROS log file is kept beside its node log, not added to ~/.ros/log
    assert len(list((tmp_path / 'match.run' / 'logs' / 'ros').glob('*.log'))) == 15
    # a match over (time_over) is no simulator gone: no node warned of missing percepts or team strategy
    for node_log in (tmp_path / 'match.run' / 'logs').glob('*.log'):
        text = node_log.read_text()
        assert 'no percept for over' not in text and 'no team strategy' not in text, (node_log.name, text[-2000:])
    # the field at six cycles is drawn beside the log, the replay only when asked for (--render)
    assert f'wrote {tmp_path / "match.png"}' in out and (tmp_path / 'match.png').read_bytes()[:4] == b'\x89PNG'
    assert sorted(p.name for p in tmp_path.iterdir()) == ['match.jsonl', 'match.png', 'match.run']


def test_the_same_seed_gives_the_same_match_though_nodes_stall(tmp_path):
    """Sync mode is reproducible: two matches with one seed, run at the same time (so scheduled differently),
    have the same ground truth at every cycle, across a half-time and every layer's decisions, though in the
    second a skill node, an individual-strategy node and (three times) a captain stall for 1.2 s (SIGSTOP),
    longer than a wait of the simulator's used to be (1 s) and than the nodes' own waits (0.5 s). After a stall
    a node gets what came meanwhile in no order between topics: the captain's next percept before its
    player's command of the cycle before, now and then (two in twenty 1.2 s stalls, measured), which it took
    for a wait run out until percepts waited their turn."""
    logs = [tmp_path / f'run{i}.jsonl' for i in (1, 2)]
    # 1000 cycles: the five stalls take 8.5 s, and a quiet machine plays about 100 cycles a second between them
    procs = [il('--players', '3', '--half-time', '500', '--seed', '4', '--log', str(log),
                '--json', env_domain=fresh_domain()) for log in logs]
    read_until(procs[1], 'play_on')                 # a progress line: past the kick-off
    for module, namespace in (('il_skills.node', '/left/p1'), ('il_individual.node', '/right/p2'),
                              ('il_team.node', '/left'), ('il_team.node', '/left'), ('il_team.node', '/left')):
        pid = node_pid(procs[1], module, namespace)
        os.kill(pid, signal.SIGSTOP)
        try:
            time.sleep(1.2)
        finally:
            os.kill(pid, signal.SIGCONT)
        time.sleep(0.5)
    assert procs[1].poll() is None                  # the stalls were in the match, not after it
    results = []
    for proc in procs:
        out, _ = proc.communicate(timeout=240)
        results.append(played(proc.returncode, out))
        assert 'not reproducible' not in out, out[-3000:]
    assert [r['waits_ran_out'] for r in results] == [{}, {}]
    truths = [ground_truth(log) for log in logs]
    assert len(truths[0]) == 1001 and truths[0][-1]['cycle'] == 1000
    assert first_difference(*truths) is None, first_difference(*truths)
    moved = {(p['x'], p['y']) for p in truths[0][-1]['players']} != {(p['x'], p['y']) for p in truths[0][0]['players']}
    assert moved


def test_a_match_is_the_same_whether_its_nodes_run_a_process_each_or_a_player_or_a_side_to_one(tmp_path):
    """--group: the same nodes in fewer processes (il_msgs_py.host) play the same match, cycle for cycle, and
    each still says what it took and waited for (read from its host's log by its logger's name). An external
    node stays a process of its own. Played at the same time, so scheduled differently."""
    external = f'cmd:{sys.executable} {HERE / "external_individual.py"} {{side}} {{unum}}'
    logs = {g: tmp_path / f'{g}.jsonl' for g in ('node', 'player', 'side')}
    procs = {g: il('--players', '3', '--half-time', '150', '--seed', '5', '--log', str(log), '--json', '--group', g,
                   '--right-individual', external, env_domain=fresh_domain()) for g, log in logs.items()}
    for group, processes in (('node', 15), ('player', 12), ('side', 6)):
        out, _ = procs[group].communicate(timeout=280)
        result = played(procs[group].returncode, out)
        # the simulator; left: 3 players' two nodes and a captain; right: 3 skill nodes (each its player's only
        # built-in node), a captain, 3 external nodes
        assert f'started {processes} processes' in out and 'all 15 nodes up' in out, (group, out[-3000:])
        assert result['cycles'] == 300 and result['inputs_without_messages'] == {}, (group, result)
        assert result['waits_ran_out'] == {}, (group, result)
    run_logs = tmp_path / 'side.run' / 'logs'
    assert sorted(p.name for p in run_logs.glob('*.log')) == (
        ['left.log', 'right.log'] + [f'right.p{u}.individual.log' for u in (1, 2, 3)] + ['sim.log'])
    assert (run_logs / 'left.log').read_text().count(': accepted {') == 7           # one summary a node
    truths = {g: ground_truth(log) for g, log in logs.items()}
    assert len(truths['node']) == 301
    for group in ('player', 'side'):
        assert first_difference(truths['node'], truths[group]) is None, (group, first_difference(truths['node'],
                                                                                              truths[group]))


def test_a_side_plays_the_learned_layers_of_its_weights_folder(tmp_path):
    """--left-weights DIR: the left nodes read their layers from DIR, as a stack retrained into one folder
    (README, "Training, bottom-up") is played. A folder of the shipped files plays the shipped team's match
    cycle for cycle; with a captain table that picks the other formations the left team stands elsewhere; with
    a corrupt dribble table the left players' nodes stop at once, naming that file."""
    shipped_stack(tmp_path / 'same')
    contrary_captain(shipped_stack(tmp_path / 'contrary'))
    (shipped_stack(tmp_path / 'corrupt') / 'dribble.npz').write_bytes(b'not a weights file')
    logs = {name: tmp_path / f'{name}.jsonl' for name in ('shipped', 'same', 'contrary')}
    procs = {name: il('--players', '2', '--half-time', '30', '--seed', '2', '--log', str(log), '--json',
                      *(('--left-weights', str(tmp_path / name)) if name != 'shipped' else ()),
                      env_domain=fresh_domain()) for name, log in logs.items()}
    for name, proc in procs.items():
        out, _ = proc.communicate(timeout=240)
        assert played(proc.returncode, out)['waits_ran_out'] == {}, name
    truths = {name: ground_truth(log) for name, log in logs.items()}
    assert len(truths['shipped']) == 61
    assert first_difference(truths['shipped'], truths['same']) is None
    assert first_difference(truths['shipped'], truths['contrary']) is not None
    proc = il('--players', '1', '--log', str(tmp_path / 'corrupt.jsonl'), '--left-weights', str(tmp_path / 'corrupt'),
              env_domain=fresh_domain())
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 2 and f'{tmp_path}/corrupt/dribble.npz is corrupt' in out, out[-3000:]
    assert re.search(r'node /left/p1/(skills|individual) exited', out) and 'no match was played' in out


def test_cycles_the_log_lost_are_counted_and_said(tmp_path):
    """il match stopped for 5 s (SIGSTOP) while the simulator plays on (some 130 cycles a second here): its
    /world reader keeps the last 100 messages, so the log misses cycles. il match says how many, and --json has
    them, rather than leave a log that silently lacks them."""
    log = tmp_path / 'm.jsonl'
    proc = il('--players', '1', '--half-time', '1000', '--seed', '5', '--log', str(log), '--json',
              env_domain=fresh_domain())
    read_until(proc, 'cycles/s')                      # a progress line: the match is being played
    os.kill(proc.pid, signal.SIGSTOP)
    try:
        time.sleep(5.0)
    finally:
        os.kill(proc.pid, signal.SIGCONT)
    out, _ = proc.communicate(timeout=240)
    result = played(proc.returncode, out)
    cycles = [json.loads(line)['cycle'] for line in log.read_text().splitlines()]
    missing = result['log_missing_cycles']
    assert result['cycles'] == 2000 and missing > 0 and len(set(cycles)) == 2001 - missing
    assert f'the match log misses {missing} of the 2001 cycles played' in out


def test_ctrl_c_stops_every_process_it_started_and_says_the_match_was_interrupted():
    proc = il('--players', '2', '--half-time', '3000', '--json', env_domain=fresh_domain(), pictures=True)
    read_until(proc, 'all ')
    started = descendants(proc.pid)
    assert len(alive(started)) >= 8                 # sim, 4 skills, 4 individual, 2 captains (+ their threads)
    read_until(proc, 'play_on')                     # a progress line of the match under way
    os.killpg(proc.pid, signal.SIGINT)              # what the terminal does on Ctrl-C
    out, _ = proc.communicate(timeout=60)
    time.sleep(0.5)
    assert alive(started) == set()
    # not to be taken for a result: its own exit code and score line, and the JSON says so
    assert proc.returncode == 130, out
    assert 'interrupted: score ' in out and 'final score' not in out, out
    assert 'wrote ' not in out, out                 # and it answers at once: no picture drawn
    result = json.loads(out.strip().splitlines()[-1])
    assert result['interrupted'] is True and 0 < result['cycles'] < 6000, out


def test_ctrl_c_while_the_nodes_start_is_an_interruption_not_an_error():
    proc = il('--players', '2', env_domain=fresh_domain())
    read_until(proc, 'started ')                    # the processes are starting
    started = descendants(proc.pid)
    os.killpg(proc.pid, signal.SIGINT)
    out, _ = proc.communicate(timeout=60)
    time.sleep(0.5)
    assert alive(started) == set()
    assert proc.returncode == 130, out
    assert 'error' not in out and 'final score' not in out, out
    assert 'interrupted' in out, out


def test_a_node_killed_mid_match_is_reported_and_the_match_finishes():
    """The match goes on without a killed node, and says that it is no replay of its seed once a node has
    waited in vain: here a skill node whose individual-strategy node stalls for longer than that wait."""
    # 1200 cycles: at 2 v 2 a quiet machine plays 120 cycles a second, and progress lines come 2 s apart
    proc = il('--players', '2', '--half-time', '600', '--json', env_domain=fresh_domain())
    logs = Path(re.search(r'logs in (\S+)', ''.join(read_until(proc, 'logs in '))).group(1))
    read_until(proc, 'cycle ')
    read_until(proc, 'cycle ')                      # the second progress line: the match is under way
    os.kill(node_pid(proc, 'il_individual.node', '/left/p2'), signal.SIGKILL)
    stalled = node_pid(proc, 'il_individual.node', '/right/p1')
    os.kill(stalled, signal.SIGSTOP)
    try:    # until its skill node's wait (6 s) has run out, however loaded the machine
        end = time.monotonic() + 60
        while b'no request of cycle' not in (logs / 'right.p1.skills.log').read_bytes() and time.monotonic() < end:
            time.sleep(0.2)
    finally:
        os.kill(stalled, signal.SIGCONT)
    out, _ = proc.communicate(timeout=200)
    result = played(proc.returncode, out)
    assert 'node /left/p2/individual exited with code -9' in out
    assert result['cycles'] == 1200
    ran_out = result['waits_ran_out']
    assert ran_out['/right/p1/skills'] == {'request': 1}, out
    # the killed node's skill node may have waited for it once; the stalled node catching up may have acted
    # on a percept before the command it replays
    assert set(ran_out) <= {'/right/p1/skills', '/left/p2/skills', '/right/p1/individual'}, out
    assert 'not reproducible from seed 0: waits ran out' in out and "/right/p1/skills {'request': 1}" in out


def test_a_killed_skill_node_is_restarted_and_plays_again():
    """In real time (the server's own mode: 10 cycles a second) a SIGKILLed skill node, restarted by
    --restart-dead, plays again once DDS has linked its new process, which the participants' announcements
    (ten in its first half second, then one a second: fastdds_profile.xml) bound to a few seconds. How many
    cycles it takes is a speed figure (9-21 measured), not a target checked here. (In sync mode cycles are
    not time: the simulator runs as fast as the live players let it while DDS discovers the new node.)"""
    proc = il('--players', '2', '--half-time', '100', '--mode', 'realtime', '--restart-dead', '--json',
              env_domain=fresh_domain())
    read_until(proc, 'all ')
    time.sleep(6.0)                                  # well into the match
    os.kill(node_pid(proc, 'il_skills.node', '/left/p2'), signal.SIGKILL)
    out, _ = proc.communicate(timeout=250)
    played(proc.returncode, out)
    assert 'restarted /left/p2/skills' in out
    back = [line for line in out.splitlines() if line.startswith('player left/2 plays again')]
    assert back, out
    print(f'\n{back[0]}')
    after_up = int(back[0].split(': ')[1].split()[0])
    assert 0 <= after_up < 100                       # ten announcement periods


def test_a_node_that_never_comes_up_is_named_and_no_match_is_played(tmp_path):
    """A layer's process that never makes its node (here a third-party one that only sleeps): il match names
    it once --startup-timeout is over and exits non-zero; the simulator, which starts a match only once
    il match observes /world (after every node is up), has not played a cycle in vain meanwhile."""
    sleeper = tmp_path / 'sleeper.py'
    sleeper.write_text('import time\ntime.sleep(600)\n')
    log = tmp_path / 'match.jsonl'
    proc = il('--players', '1', '--half-time', '50', '--startup-timeout', '15', '--log', str(log),
              '--right-individual', f'cmd:{sys.executable} {sleeper}', env_domain=fresh_domain())
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode != 0
    assert "nodes not up after 15 s: ['/right/p1/individual']" in out, out
    sim_log = (tmp_path / 'match.run' / 'logs' / 'sim.log').read_text()
    assert 'waiting for 2 players and 1 observers' in sim_log, sim_log
    assert 'stopped before the match started' in sim_log and ' cycles in ' not in sim_log, sim_log
    assert not log.exists() or log.read_text() == ''


def test_a_node_up_but_not_in_the_ros_graph_is_restarted_once(tmp_path):
    """A node whose process logged its start-up but which the ROS graph does not list (DDS discovery missed it;
    here a third-party layer that logs a line and sleeps, the first time it is started) is restarted at half
    --startup-timeout, and the match is played with the new one."""
    flaky = tmp_path / 'flaky.sh'
    node = f'{sys.executable} {HERE / "external_individual.py"}'
    flaky.write_text(f'if [ -e {tmp_path}/started ]; then exec {node} "$@"; fi\n'
                     f'touch {tmp_path}/started; echo "started, but makes no ROS node"; exec sleep 600\n')
    proc = il('--players', '1', '--half-time', '30', '--startup-timeout', '40', '--json',
              '--log', str(tmp_path / 'match.jsonl'), '--right-individual', f'cmd:sh {flaky} {{side}} {{unum}}',
              env_domain=fresh_domain())
    out, _ = proc.communicate(timeout=180)
    result = played(proc.returncode, out)
    assert result['cycles'] == 60
    assert re.search(r'/right/p1/individual logged its start-up \d+ s ago but is not in the ROS graph: '
                     r'restarting it', out), out
    assert out.count('restarting it') == 1 and 'all 7 nodes up' in out
    log = (tmp_path / 'match.run' / 'logs' / 'right.p1.individual.log').read_text()
    assert log.startswith('started, but makes no ROS node')          # the first process's line is kept


def test_a_node_that_dies_while_the_nodes_start_ends_il_match_at_once(tmp_path):
    """A node that exits before every node is up (a layer that cannot start) is named with its last lines
    and il match ends with one line, exit code 2, instead of waiting for it until --startup-timeout (here
    longer than the test waits); with --restart-dead it is restarted first, up to 3 times."""
    failing = f"cmd:{sys.executable} -c 'import sys; print(\"cannot start\"); sys.exit(3)'"
    for extra, restarts in (([], 0), (['--restart-dead'], 3)):
        proc = il('--players', '1', '--half-time', '50', '--startup-timeout', '600', '--right-individual', failing,
                  '--log', str(tmp_path / f'restarts{restarts}.jsonl'), *extra, env_domain=fresh_domain())
        out, _ = proc.communicate(timeout=120)
        assert proc.returncode == 2, out
        assert out.count('node /right/p1/individual exited with code 3; last lines:\ncannot start') == restarts + 1
        assert out.count('restarted /right/p1/individual') == restarts, out
        assert out.rstrip().endswith('il match: error: /right/p1/individual exited before the match began '
                                     '(exit code 3): no match was played'), out


def test_a_node_that_dies_once_every_node_is_up_and_before_cycle_0_ends_il_match_at_once(tmp_path):
    """A node can be in the ROS graph before it has loaded its layer (a skill node with a corrupt dribble table,
    once in CI): one that dies after il match has seen every node up but before the first cycle also ends il
    match, no match played, not a match without it."""
    dying = f'cmd:{sys.executable} {HERE / "individual_that_dies_at_kick_off.py"} {{side}} {{unum}}'
    log = tmp_path / 'm.jsonl'
    proc = il('--players', '1', '--half-time', '50', '--right-individual', dying, '--log', str(log),
              env_domain=fresh_domain())
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 2 and 'all 7 nodes up' in out, out
    assert 'node /right/p1/individual exited with code 3; last lines:\ngiving up at kick-off' in out, out
    assert out.rstrip().endswith('il match: error: /right/p1/individual exited before the match began '
                                 '(exit code 3): no match was played'), out
    assert 'the match goes on without it' not in out and log.read_text() == ''


def test_a_log_that_cannot_be_written_stops_the_match_with_one_line_and_keeps_the_cycles_before(tmp_path):
    """A full disk under the match log (here il match's own file-size limit, lowered once every node is up,
    which its nodes, started before, do not share): il match stops every process it started, says so in one
    line with the cycle and the score, exit code 2, no traceback; the log keeps every cycle before, and
    il replay reads it."""
    log = tmp_path / 'match.jsonl'
    proc = il('--players', '1', '--half-time', '300', '--log', str(log), env_domain=fresh_domain())
    read_until(proc, 'all ')
    started = descendants(proc.pid)
    limit = log.stat().st_size + 30_000
    resource.prlimit(proc.pid, resource.RLIMIT_FSIZE, (limit, limit))
    out, _ = proc.communicate(timeout=120)
    time.sleep(0.5)
    assert alive(started) == set()
    assert proc.returncode == 2, out
    assert 'Traceback' not in out, out
    said = re.search(rf'^il match: error: cannot write the match log {re.escape(str(log))} at cycle (\d+) '
                     r'\(score 0:0\): File too large; the match was stopped, and the log keeps the cycles before$',
                     out, re.MULTILINE)
    assert said, out
    kept = []
    for line in log.read_text().splitlines():
        try:
            kept.append(json.loads(line)['cycle'])
        except json.JSONDecodeError:          # the line the limit cut short: the last one
            break
    assert kept == list(range(int(said.group(1)))), kept[-3:]
    replay = subprocess.run([sys.executable, '-m', 'il_cli.main', 'replay', str(log)], capture_output=True,
                            text=True, timeout=60)
    assert replay.returncode == 0 and f'{kept[-1]} cycles' in replay.stdout, replay.stdout + replay.stderr


def test_a_second_match_on_the_domain_is_refused_and_the_first_takes_none_of_its_messages(tmp_path, ros_graph):
    """One match a ROS domain: a second il match there stops before its first cycle, and the first takes no
    /world or /game but its own simulator's (their match id), so its score and log stay its own, but says that
    it was shared."""
    from std_msgs.msg import String

    from il_msgs_py import contract
    from il_msgs_py.messages import BallTruth, GameState, WorldState
    from il_msgs_py.qos import topic_qos

    log = tmp_path / 'first.jsonl'
    first = il('--players', '1', '--half-time', '100000', '--log', str(log), '--json', env_domain=ros_graph.domain)
    read_until(first, 'cycles/s')
    second = il('--players', '1', '--log', str(tmp_path / 'second.jsonl'), env_domain=ros_graph.domain)
    out, _ = second.communicate(timeout=120)
    assert second.returncode == contract.EXIT_DOMAIN_TAKEN, out
    # the first match's latched /game (or its /sim/stats, whichever came first: CI saw both) came in before the
    # second's first cycle: it stopped at once, its players soon gone
    assert re.search(rf'another match is playing on ROS_DOMAIN_ID={ros_graph.domain} \(a (game|sim_stats) message '
                     'of another match', out), out
    assert 'final score' not in out and not (tmp_path / 'second.jsonl').read_text()

    # a simulator of another match (a foreign match id) that calls time over at 9:9: not taken for the first's
    game = GameState(cycle=5, play_mode='time_over', score_left=9, score_right=9, half=2, team_size_left=1,
                     team_size_right=1, match='another')
    world = WorldState(cycle=5, play_mode='time_over', score_left=9, score_right=9, ball=BallTruth(0, 0, 0, 0),
                       players=(), match='another')
    game_pub = ros_graph.node.create_publisher(String, contract.GAME_TOPIC, topic_qos('game'))
    world_pub = ros_graph.node.create_publisher(String, contract.WORLD_TOPIC, topic_qos('world'))
    end = time.monotonic() + 3.0
    while time.monotonic() < end:
        game_pub.publish(game.encode())
        world_pub.publish(world.encode())
        ros_graph.executor.spin_once(timeout_sec=0.1)
    assert first.poll() is None                     # the other match's time over did not end this one
    os.killpg(first.pid, signal.SIGINT)
    out, _ = first.communicate(timeout=60)
    assert first.returncode == 130, out
    result = json.loads(out.strip().splitlines()[-1])
    assert result['shared_domain_from_cycle'] is not None, out
    assert f'another match shares ROS_DOMAIN_ID={ros_graph.domain} from cycle' in out
    taken = re.search(r"its messages not taken: (\{.*\})\)", out)
    assert taken and {'game', 'world'} <= set(ast.literal_eval(taken.group(1))), out
    records = [json.loads(line) for line in log.read_text().splitlines()]
    assert all('match' not in r and r['score_left'] != 9 for r in records)
    # its result is its own game's (the other's said cycle 5 at 9:9); after a Ctrl-C its last /game may be a
    # cycle or so past the last /world it logged
    assert result['score'] != [9, 9] and records[-1]['cycle'] <= result['cycles'] <= records[-1]['cycle'] + 5
    # its simulator saw the other one too, in play: a warning, said once, and it played on
    sim_log = (tmp_path / 'first.run' / 'logs' / 'sim.log').read_text()
    assert sim_log.count(f'another simulator publishes /game on ROS_DOMAIN_ID={ros_graph.domain} at cycle') == 1
