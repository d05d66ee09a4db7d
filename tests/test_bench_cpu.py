"""The bench's CPU figures: a match's CPU a cycle (/proc) and the CPU of one message delivery."""
import json
import os
import subprocess
import sys
import time

from il_cli.bench import _cpu_seconds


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
