"""Stopping what il started: a node with whatever it started (a `cmd:` layer is often a wrapper, such as
`sh -c ...` or `ros2 run ...`, whose own children do the work), and il bench's match on SIGTERM."""
import os
import signal
import subprocess
import sys
import time

from proctree import alive, descendants

from il_cli.processes import ProcessGroup


def _started(group, name, script):
    """A node run as `sh -c script`, and the processes it started, once they are there."""
    node = group.start(name, ['sh', '-c', script])
    deadline = time.monotonic() + 10
    while not descendants(node.popen.pid):
        assert time.monotonic() < deadline, f'{script!r} started nothing'
        time.sleep(0.05)
    return node, descendants(node.popen.pid)


def test_stop_all_stops_what_a_wrapped_command_started(tmp_path):
    # a non-interactive shell's background job ignores SIGINT: the wrapper goes, its child stays for SIGTERM
    group = ProcessGroup(log_dir=tmp_path)
    node, children = _started(group, '/left/p1/skills', 'sleep 300 & wait')
    group.stop_all(grace_s=0.5)
    assert node.popen.returncode is not None
    assert alive(children) == set()
    assert group.alive() == []


def test_interrupt_reaches_what_a_wrapped_command_started_but_not_the_one_kept(tmp_path):
    group = ProcessGroup(log_dir=tmp_path)
    kept, kept_children = _started(group, '/sim', 'sleep 300; true')
    player, player_children = _started(group, '/left/p1/individual', 'sleep 300; true')
    try:
        group.interrupt(keep=kept)
        deadline = time.monotonic() + 10
        while group.alive() != [kept] and time.monotonic() < deadline:
            time.sleep(0.05)
        assert group.alive() == [kept]
        assert alive(player_children) == set() and alive(kept_children) == kept_children
    finally:
        group.stop_all(grace_s=0.5)
    assert alive(kept_children) == set()


# il match's stand-in for il bench: it says when it answers SIGINT, and what it got
STAND_IN = """
import pathlib, signal, sys, time
signal.signal(signal.SIGINT, lambda *_: (pathlib.Path(sys.argv[1]).write_text('SIGINT'), sys.exit(130)))
pathlib.Path(sys.argv[1]).write_text('ready')
print('cycle     1', flush=True)
time.sleep(300)
"""


def test_sigterm_to_il_bench_match_stops_its_il_match_as_ctrl_c_does(tmp_path):
    said = tmp_path / 'said'
    bench = subprocess.Popen([sys.executable, '-c', f"""
import subprocess, sys
from il_cli.main import main
started = subprocess.Popen
subprocess.Popen = lambda argv, **kw: started([sys.executable, '-c', {STAND_IN!r}, {str(said)!r}], **kw)
sys.exit(main(['bench', 'match', '--sizes', '1', '--cycles', '5']))
"""], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    children = set()
    try:
        deadline = time.monotonic() + 30
        while not (said.is_file() and said.read_text() == 'ready'):
            assert time.monotonic() < deadline and bench.poll() is None, 'the stand-in never came up'
            time.sleep(0.05)
        children = descendants(bench.pid)
        os.kill(bench.pid, signal.SIGTERM)
        _, err = bench.communicate(timeout=30)
    finally:
        if bench.poll() is None:
            bench.kill()
            bench.communicate()
        for pid in alive(children):         # what a bench that did not pass the signal on left behind
            os.kill(pid, signal.SIGKILL)
    assert bench.returncode == 130 and err.strip().splitlines()[-1] == 'il bench: interrupted', err
    assert said.read_text() == 'SIGINT'
    assert children and alive(children) == set()
