"""The bench's CPU figures: a match's CPU a cycle (/proc), what else took the machine's cores meanwhile, and the
CPU of one message delivery."""
import json
import os
import subprocess
import sys
import time

from il_cli.bench import (_cpu_seconds, _cpu_seconds_by_kind, cpu_ms_per_cycle_by_kind, machine_during,
                          machine_seconds, reference_loop_ms)


def test_cpu_seconds_counts_what_a_busy_process_used_and_nothing_for_one_that_is_gone():
    busy = subprocess.Popen([sys.executable, '-c', 'import time\nt = time.process_time()\n'
                             'while time.process_time() - t < 0.6: pass\ninput()'],
                            stdin=subprocess.PIPE, text=True)
    try:
        before = _cpu_seconds([busy.pid])
        end = time.monotonic() + 60
        while _cpu_seconds([busy.pid]) < 0.5 and time.monotonic() < end:   # it busy-loops 0.6 s of CPU, then waits
            time.sleep(0.01)
        used = _cpu_seconds([busy.pid])
    finally:
        busy.communicate('\n', timeout=30)
    assert 0.0 <= before < used and 0.5 <= used < 2.0
    assert _cpu_seconds([busy.pid]) == 0.0           # reaped: no /proc entry, nothing counted


def test_cpu_by_kind_gives_each_process_to_the_kind_of_its_node_name_even_once_it_has_exited():
    """A node process's CPU counts for its node name (`-r __node:=NAME`, as il match starts every node), il
    match's for 'il match', a host of several nodes' (il match --group) for 'host', anything else's for 'other';
    each kind with how many processes it has. A node that
    has exited but is not reaped yet (a match's players at its end) has no command line left: it keeps its kind."""
    spin = ('import sys, time\nt = time.process_time()\n'
            'while time.process_time() - t < float(sys.argv[1]): pass\ninput()')
    procs = {name: subprocess.Popen([sys.executable, '-c', spin, seconds, *remap], stdin=subprocess.PIPE, text=True)
             for name, seconds, remap in (('skills', '0.6', ('--ros-args', '-r', '__node:=skills')),
                                          ('sim', '0', ('--ros-args', '-r', '__node:=sim')), ('other', '0', ()),
                                          ('host', '0', ('il_msgs_py.host', 'a:B', '--ros-args', '-r', '__node:=sim',
                                                         '--', 'a:C', '--ros-args', '-r', '__node:=skills', '--')))}
    pids = [p.pid for p in procs.values()] + [os.getpid()]
    kinds = {os.getpid(): 'il match'}
    try:
        end = time.monotonic() + 60
        while _cpu_seconds([procs['skills'].pid]) < 0.5 and time.monotonic() < end:
            time.sleep(0.01)
        by_kind = _cpu_seconds_by_kind(pids, kinds)
        assert sorted(by_kind) == ['host', 'il match', 'other', 'sim', 'skills']
        assert all(count == 1 for _, count in by_kind.values())
        assert 0.5 <= by_kind['skills'][0] < 2.0 and by_kind['sim'][0] < 0.4 and by_kind['other'][0] < 0.4
        assert by_kind['host'][0] < 0.4
        skills = procs['skills']
        skills.stdin.write('\n')
        skills.stdin.close()
        status = f'/proc/{skills.pid}/status'
        while 'zombie' not in open(status).read() and time.monotonic() < end:
            time.sleep(0.01)
        assert open(f'/proc/{skills.pid}/cmdline').read() == ''          # exited: no command line to read
        after = _cpu_seconds_by_kind(pids, kinds)
        assert after['skills'][1] == 1 and after['skills'][0] >= by_kind['skills'][0]
    finally:
        for p in procs.values():
            if p.stdin.closed:
                p.wait(timeout=30)
            else:
                p.communicate('\n', timeout=30)


def test_a_matchs_cpu_a_cycle_runs_from_its_first_progress_line_to_the_first_at_its_last_cycle():
    # (cycle, {kind: (CPU seconds so far, processes)}): the lines after the one at cycle 600 show the same
    # cycle while the nodes are stopped, whose CPU is the teardown's, not the match's
    samples = [(100, {'sim': (1.0, 1), 'skills': (2.0, 2)}),
               (350, {'sim': (2.0, 1), 'skills': (4.5, 2)}),
               (600, {'sim': (3.0, 1), 'skills': (7.0, 2), 'other': (0.5, 1)}),
               (600, {'sim': (9.0, 1), 'skills': (20.0, 2), 'other': (0.9, 1)})]
    assert cpu_ms_per_cycle_by_kind(samples) == {'other': {'ms': 1.0, 'processes': 1},
                                                 'sim': {'ms': 4.0, 'processes': 1},
                                                 'skills': {'ms': 10.0, 'processes': 2}}
    assert cpu_ms_per_cycle_by_kind(samples[:1]) is None and cpu_ms_per_cycle_by_kind([]) is None
    assert cpu_ms_per_cycle_by_kind([samples[2], samples[3]]) is None        # no cycle played between them


def test_how_the_machine_ran_is_read_over_the_same_played_window():
    # as above, with the machine's (busy, stolen, in all) seconds of all cores and the reference loop's ms at
    # each sample: over cycles 100-600 the match used 7.5 s of the 10 s the cores were busy, 20 s of their time
    # in all, 1 s of it stolen, and the loop took 8, 15 and 9 ms (the teardown's 30 is left out)
    samples = [(100, {'sim': (1.0, 1), 'skills': (2.0, 2)}),
               (350, {'sim': (2.0, 1), 'skills': (4.5, 2)}),
               (600, {'sim': (3.0, 1), 'skills': (7.0, 2), 'other': (0.5, 1)}),
               (600, {'sim': (9.0, 1), 'skills': (20.0, 2), 'other': (0.9, 1)})]
    machine = [(100.0, 1.0, 200.0, 8.0), (104.0, 1.5, 210.0, 15.0), (110.0, 2.0, 220.0, 9.0),
               (150.0, 9.0, 240.0, 30.0)]
    assert machine_during(samples, machine) == {'stolen': 0.05, 'outside': 0.125, 'loop_ms': 9.0}
    # the match's processes can count a tick more than the machine did (each rounds on its own): never below 0
    assert machine_during(samples[:3], [(100.0, 1.0, 200.0, 8.0), (104.0, 1.5, 210.0, 8.0),
                                        (107.0, 1.0, 220.0, 8.0)]) == {'stolen': 0.0, 'outside': 0.0, 'loop_ms': 8.0}
    assert machine_during(samples[2:], machine[2:]) is None and machine_during([], []) is None


def test_the_reference_loop_counts_its_own_cpu_not_the_time_it_waits_for_a_core():
    """With every core taken by busy processes, the loop's wall time grows with the wait for a core, its CPU
    time does not: the figure says how fast the machine runs code, not how busy it is."""
    busy = [subprocess.Popen([sys.executable, '-c', 'while True: pass']) for _ in range(2 * os.cpu_count())]
    try:
        time.sleep(1.0)                     # each of them spinning
        t = time.perf_counter()
        cpu = reference_loop_ms(repeats=5)
        wall = (time.perf_counter() - t) * 1e3 / 5
    finally:
        for p in busy:
            p.kill()
            p.wait()
    # twice as many busy processes as cores, and the loop: each gets under half a core, so the loop's wall time
    # is over twice its CPU time
    assert 0.0 < cpu and wall > 1.5 * cpu, (cpu, wall)


def test_the_machines_cpu_seconds_count_a_busy_process_and_every_cores_time():
    busy = subprocess.Popen([sys.executable, '-c', 'import time\nt = time.process_time()\n'
                             'while time.process_time() - t < 0.6: pass'])
    t0, (b0, s0, a0) = time.monotonic(), machine_seconds()
    busy.wait(timeout=60)
    t1, (b1, s1, a1) = time.monotonic(), machine_seconds()
    assert b1 - b0 >= 0.5 and s1 >= s0 and b1 - b0 <= a1 - a0
    # each core's time counts, busy, idle or stolen: the wall time times the cores, to within /proc's ticks
    assert 0.5 * (t1 - t0) * os.cpu_count() < a1 - a0 < 1.5 * (t1 - t0) * os.cpu_count() + 0.05


def test_bench_messaging_measures_the_cpu_of_a_delivery_against_the_10x_budget(ros_domain):
    env = {**os.environ, 'ROS_DOMAIN_ID': str(ros_domain), 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    out = subprocess.run([sys.executable, '-m', 'il_cli.main', 'bench', 'messaging', '--round-trips', '300',
                          '--json'], env=env, capture_output=True, text=True, timeout=200)
    assert out.returncode == 0, out.stderr
    row = json.loads(out.stdout.strip().splitlines()[-1])
    assert row['round_trips'] == 300 and row['bytes'] == 1900 and row['resent'] >= 0
    # a delivery costs both processes some CPU (tens of microseconds at least), far below a millisecond
    assert 5.0 < row['cpu_us_per_delivery'] < 5000.0
    assert row['cpu_ms_per_cycle_at_10x_real_time'] == os.cpu_count() * 10.0
    assert row['deliveries_that_fill_it'] == int(os.cpu_count() * 1e4 / row['cpu_us_per_delivery'])
    assert 'us of CPU' in out.stderr


def test_bench_messaging_refuses_a_bad_flag():
    out = subprocess.run([sys.executable, '-m', 'il_cli.main', 'bench', 'messaging', '--round-trips', '0'],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and 'at least 1' in out.stderr
