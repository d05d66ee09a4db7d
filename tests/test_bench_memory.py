"""The bench's memory of two processes together: shared pages counted once."""
import os
import subprocess
import sys
import time

import pytest

from il_cli.bench import _memory_mb, _union_mb


@pytest.mark.skipif(os.geteuid() != 0, reason='page frame numbers in /proc/<pid>/pagemap are root only')
def test_two_processes_together_count_their_shared_libraries_once():
    code = 'import numpy, sys; sys.stdout.write("up\\n"); sys.stdout.flush(); sys.stdin.read()'
    procs = [subprocess.Popen([sys.executable, '-c', code], stdin=subprocess.PIPE, stdout=subprocess.PIPE)
             for _ in range(2)]
    try:
        for p in procs:
            assert p.stdout.readline() == b'up\n'
        time.sleep(0.2)
        rss = [_memory_mb(p.pid)[0] for p in procs]
        alone = _union_mb([procs[0].pid])
        together = _union_mb([p.pid for p in procs])
    finally:
        for p in procs:
            p.stdin.close()
            p.wait()
    assert abs(alone - rss[0]) < 0.05 * rss[0]          # one process: its RSS
    # numpy and the interpreter are mapped by both: together is well under the sum, above either alone
    assert max(rss) < together < 0.85 * sum(rss)
