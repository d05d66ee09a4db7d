"""The CPU one message delivery costs between two il-style node processes: the floor under a match's cycle.

`il bench messaging` starts two processes, each a bare rclpy node spun the way every il node spins
(il_msgs_py.node_main.executor, spin_once), that bounce a std_msgs/String of a percept's size back and forth
over reliable topics. A delivery (one publish in one process, one take in the other, with the payload's
serialisation) then costs the CPU both processes used, summed, over the number of messages delivered.

Run as `python -m il_cli.bench_messaging echo|send N BYTES` by `measure`; each side prints its CPU seconds
over the N round trips as one JSON line.
"""
from __future__ import annotations

import json
import resource
import subprocess
import sys
import time

PING, PONG = '/il_bench/ping', '/il_bench/pong'


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def worker(role: str, n: int, size: int) -> None:
    import rclpy
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    from il_msgs_py import node_main

    rclpy.init()
    node = Node(f'il_bench_{role}')
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    ex = node_main.executor(node)
    reply = String(data='y' * size)
    got = [0]
    out, into = (PONG, PING) if role == 'echo' else (PING, PONG)
    pub = node.create_publisher(String, out, qos)

    def on_message(_msg):
        got[0] += 1
        if role == 'echo':
            pub.publish(reply)
    node.create_subscription(String, into, on_message, qos)
    while pub.get_subscription_count() == 0 or node.count_publishers(into) == 0:
        ex.spin_once(timeout_sec=0.1)
    time.sleep(0.5)                                      # both ends matched both ways
    start, t0 = _cpu(), time.monotonic()
    if role == 'send':
        for i in range(n):
            pub.publish(reply)
            while got[0] <= i:
                ex.spin_once(timeout_sec=1.0)
    else:
        while got[0] < n:
            ex.spin_once(timeout_sec=1.0)
    print(json.dumps({'role': role, 'cpu_s': _cpu() - start, 'wall_s': time.monotonic() - t0}), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()


def measure(n: int, size: int, timeout: float = 120.0) -> dict:
    """CPU a delivery costs (µs, both processes summed) over n round trips of `size`-byte messages.
    RuntimeError when a side fails or the two do not finish within `timeout` seconds (both are stopped)."""
    argv = [sys.executable, '-m', 'il_cli.bench_messaging']
    procs = [subprocess.Popen(argv + [role, str(n), str(size)], stdout=subprocess.PIPE, text=True)
             for role in ('echo', 'send')]
    sides = {}
    try:
        for proc in procs:
            out, _ = proc.communicate(timeout=timeout)
            if proc.returncode != 0:
                raise RuntimeError(f'a bench_messaging worker exited with code {proc.returncode}')
            line = json.loads(out.strip().splitlines()[-1])
            sides[line['role']] = line
    except subprocess.TimeoutExpired:
        raise RuntimeError(f'the two bench_messaging workers did not finish {n} round trips in {timeout:.0f} s '
                           f'(do they share ROS_DOMAIN_ID and discovery?)') from None
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    cpu = sides['send']['cpu_s'] + sides['echo']['cpu_s']
    return {'round_trips': n, 'bytes': size, 'cpu_us_per_delivery': round(cpu / (2 * n) * 1e6, 1),
            'wall_us_per_round_trip': round(sides['send']['wall_s'] / n * 1e6, 1)}

if __name__ == '__main__':
    worker(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]))
