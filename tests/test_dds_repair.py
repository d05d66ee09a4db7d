"""A reader stalled while its writer sends many samples, and then quiet, gets them soon after it resumes: the
project's Fast DDS profile makes a reliable writer send a heartbeat every 0.25 s, not Fast DDS's 3 s.

Why it matters: a node of a sync-mode match that is stalled (SIGSTOP, a slow disk, a loaded machine) while the
simulator sends a few cycles' percepts loses some of them, and a reliable reader delivers nothing after a gap
before the repair. Each new sample a writer sends carries a heartbeat, so a writer that keeps sending repairs
at once; but in sync mode the writers soon wait for the stalled node and send nothing, so the repair waits for
the writer's periodic heartbeat (measured with the 3 s period: the burst's last sample 0.9-1.9 s after the
reader resumed, or not within 1.5 s, in most stalls; with 0.25 s, 0.05-0.27 s in each, also beside a running
match).
"""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = [pytest.mark.node, pytest.mark.timeout(120)]

SCRIPT = Path(__file__).with_name('stalled_reader.py')
TOPICS = 20          # ~1.2 MB in a burst: the load at which the stalled reader loses samples here
STALLS = 4
LATE_S = 1.0         # a repair at the next 0.25 s heartbeat comes well within this; a 3 s one mostly not


def taken_samples(log: Path) -> dict[tuple[int, int], float]:
    """(topic, seq) -> when the reader took it; a line the reader is still writing is left out."""
    taken = {}
    for line in log.read_text().splitlines():
        if len(fields := line.split()) == 3:
            when, topic, seq = fields
            taken[int(topic), int(seq)] = float(when)
    return taken


def test_a_stalled_reader_gets_the_samples_sent_meanwhile_soon_after_it_resumes(tmp_path, ros_domain):
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros_domain))
    log = tmp_path / 'reader.log'
    reader = subprocess.Popen([sys.executable, str(SCRIPT), 'reader', str(TOPICS), str(log)], env=env)
    writer = subprocess.Popen([sys.executable, str(SCRIPT), 'writer', str(TOPICS)], env=env, text=True,
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE)
    try:
        assert writer.stdout.readline().strip() == 'ready'

        def burst() -> int:
            writer.stdin.write('burst\n')
            writer.stdin.flush()
            word, last = writer.stdout.readline().split()
            assert word == 'done'
            return int(last)

        first = burst()                             # unstalled, until the reader has it on every topic
        deadline = time.monotonic() + 10.0
        while not all((topic, first) in taken_samples(log) for topic in range(TOPICS)):
            assert time.monotonic() < deadline, 'the reader was not matched on every topic'
            first = burst()
        resumed = []                                # (when the reader went on, the burst's last seq)
        for _ in range(STALLS):
            reader.send_signal(signal.SIGSTOP)
            try:
                last = burst()
            finally:
                reader.send_signal(signal.SIGCONT)
            resumed.append((time.time(), last))
            time.sleep(LATE_S + 0.5)
    finally:
        for proc in (writer, reader):
            proc.kill()
            proc.wait()
    taken = taken_samples(log)
    never = float('inf')                            # not taken by the end, LATE_S + 0.5 s after resuming
    worst = [max(taken.get((topic, last), never) - at for topic in range(TOPICS)) for at, last in resumed]
    assert max(worst) < LATE_S, \
        f'seconds from resuming to the burst\'s last sample, worst topic per stall: {[round(w, 3) for w in worst]}'
