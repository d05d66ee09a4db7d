"""Run as a script, one role a process: `writer N` or `reader N FILE`, over N percept-sized topics with the
percept's QoS (reliable, volatile, keep last 5).

The writer publishes nothing until a line `burst` comes on its stdin; it then publishes on every topic at
30 Hz for BURST_S, as the simulator does for a cycle's percepts, prints `done <last seq>` and goes quiet
again, as a writer of sync mode does while it waits. It prints `ready` once every topic has its reader.
The reader logs `<receive time> <topic> <seq>` a line for every sample it takes.
"""
import sys
import threading
import time

import rclpy
from std_msgs.msg import String

from il_msgs_py import node_main
from il_msgs_py.qos import topic_qos

BURST_S = 1.0
RATE_HZ = 30.0
PAYLOAD = 'x' * 2000                       # about a percept's size


def topics(n: int) -> list[str]:
    return [f'/stalled_reader/t{i}' for i in range(n)]


def writer(n: int) -> None:
    node = rclpy.create_node('stalled_reader_writer')
    pubs = [node.create_publisher(String, t, topic_qos('percept')) for t in topics(n)]
    while min(p.get_subscription_count() for p in pubs) == 0:
        time.sleep(0.05)
    print('ready', flush=True)
    seq = 0
    for line in sys.stdin:
        if line.strip() != 'burst':
            continue
        end = time.monotonic() + BURST_S
        while time.monotonic() < end:
            seq += 1
            for pub in pubs:
                pub.publish(String(data=f'{seq} {PAYLOAD}'))
            time.sleep(1.0 / RATE_HZ)
        print(f'done {seq}', flush=True)


def reader(n: int, path: str) -> None:
    node = rclpy.create_node('stalled_reader_reader')
    out = open(path, 'w')

    def logger(i: int):
        def log(msg: String) -> None:
            out.write(f'{time.time()} {i} {msg.data.split(" ", 1)[0]}\n')
            out.flush()
        return log

    for i, topic in enumerate(topics(n)):
        node.create_subscription(String, topic, logger(i), topic_qos('percept'))
    node_main.spin(node_main.executor(node), threading.Event())     # as every il node spins; until killed


if __name__ == '__main__':
    rclpy.init()
    if sys.argv[1] == 'writer':
        writer(int(sys.argv[2]))
    else:
        reader(int(sys.argv[2]), sys.argv[3])
