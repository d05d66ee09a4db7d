"""The CPU one message delivery costs between two il-style node processes: the floor under a match's cycle.

`il bench messaging` starts two processes, each a bare rclpy node spun the way every il node spins
(il_msgs_py.node_main.executor, spin_once), that bounce a std_msgs/String of a percept's size back and forth
over reliable topics. A delivery (one publish in one process, one take in the other, with the payload's
serialisation) then costs the CPU both processes used, summed, over the number of messages delivered.

Run as `python -m il_cli.bench_messaging echo|send N BYTES` by `measure`; each side prints, as one JSON
line, the messages it took and its CPU seconds between the first and the last.
"""
from __future__ import annotations

import json
import re
import resource
import subprocess
import sys
import time

PING, PONG = '/il_bench/ping', '/il_bench/pong'


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def worker(role: str, n: int, size: int, deadline_s: float = 90.0) -> None:
    """One side: 'send' publishes a ping and waits for its pong, n times (a ping unanswered for a second is
    sent again: a message published before the other side has matched its writer is lost); 'echo' answers
    every ping until none has come for two seconds. Each prints the messages it took and its CPU seconds
    from the first message to its last; either gives up after deadline_s."""
    import rclpy
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    from il_msgs_py import node_main

    rclpy.init()
    node = Node(f'il_bench_{role}')
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    ex = node_main.executor(node)
    payload = String(data='y' * size)
    seen = {'taken': 0, 'cpu_end': None, 'wall_end': 0.0}
    out, into = (PONG, PING) if role == 'echo' else (PING, PONG)
    pub = node.create_publisher(String, out, qos)

    def on_message(_msg):
        seen['taken'] += 1
        if role == 'echo':
            pub.publish(payload)
        seen['cpu_end'], seen['wall_end'] = _cpu(), time.monotonic()
    node.create_subscription(String, into, on_message, qos)
    give_up = time.monotonic() + deadline_s
    while (pub.get_subscription_count() == 0 or node.count_publishers(into) == 0) and time.monotonic() < give_up:
        ex.spin_once(timeout_sec=0.1)
    time.sleep(0.5)
    cpu_start, wall_start, resent = _cpu(), time.monotonic(), 0
    if role == 'send':
        for i in range(n):
            pub.publish(payload)
            asked = time.monotonic()
            while seen['taken'] <= i and time.monotonic() < give_up:
                ex.spin_once(timeout_sec=0.2)
                if seen['taken'] <= i and time.monotonic() - asked > 1.0:
                    pub.publish(payload)
                    asked, resent = time.monotonic(), resent + 1
    else:
        while time.monotonic() < give_up and (seen['taken'] == 0 or time.monotonic() - seen['wall_end'] < 2.0):
            ex.spin_once(timeout_sec=0.2)
    cpu_end = seen['cpu_end'] if seen['cpu_end'] is not None else _cpu()
    print(json.dumps({'role': role, 'taken': seen['taken'], 'resent': resent, 'cpu_s': cpu_end - cpu_start,
                      'wall_s': max(seen['wall_end'] - wall_start, 0.0)}), flush=True)
    node_main.shut_down([node], ex)


def measure(n: int, size: int, timeout: float = 120.0) -> dict:
    """CPU a delivery costs (µs, both processes summed) over n round trips of `size`-byte messages.
    RuntimeError when a side fails, or the round trips are not all done, within `timeout` s."""
    import tempfile
    argv = [sys.executable, '-m', 'il_cli.bench_messaging']
    logs = {role: tempfile.TemporaryFile('w+') for role in ('echo', 'send')}
    procs = {role: subprocess.Popen(argv + [role, str(n), str(size)], stdout=subprocess.PIPE, stderr=logs[role],
                                    text=True) for role in ('echo', 'send')}
    sides = {}
    deadline = time.monotonic() + timeout
    try:
        for role, proc in procs.items():
            out, _ = proc.communicate(timeout=max(deadline - time.monotonic(), 0.1))
            lines = out.strip().splitlines()
            if proc.returncode != 0 or not lines:
                raise RuntimeError(f'the {role} worker exited with code {proc.returncode}' + _tail(logs[role], lines))
            sides[role] = json.loads(lines[-1])
    except subprocess.TimeoutExpired:
        raise RuntimeError(f'the two workers did not finish in {timeout:.0f} s' + _tail(logs['send'])) from None
    finally:
        for proc in procs.values():
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        for log in logs.values():
            log.close()
    if sides['send']['taken'] < n:
        raise RuntimeError(f"only {sides['send']['taken']} of {n} round trips came back in time")
    delivered = sides['send']['taken'] + sides['echo']['taken']
    cpu = sides['send']['cpu_s'] + sides['echo']['cpu_s']
    return {'round_trips': n, 'bytes': size, 'cpu_us_per_delivery': round(cpu / delivered * 1e6, 1),
            'wall_us_per_round_trip': round(sides['send']['wall_s'] / n * 1e6, 1),
            'resent': sides['send']['resent']}


def _tail(log, printed: list[str] = ()) -> str:
    """The last lines a worker wrote (Fast DDS logs its errors on stdout), for an error message."""
    log.seek(0)
    lines = [re.sub(r'\x1b\[[0-9;]*m', '', line) for line in [*printed, *log.read().strip().splitlines()]]
    lines = [line for line in lines if line.strip()][-2:]
    return (': ' + ' | '.join(lines)) if lines else ''


if __name__ == '__main__':
    worker(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]))
