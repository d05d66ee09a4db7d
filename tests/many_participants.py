"""Run as a script: N DDS participants in this one process (a ROS 2 context each, with one node), then print,
as JSON, how many of the N nodes each one has discovered after at most TIMEOUT seconds.

One process standing in for the N processes of a match keeps the discovery test cheap: a participant is a
participant to Fast DDS, whatever process holds it.
"""
import json
import sys
import time

import rclpy


def main(n: int, timeout: float) -> None:
    nodes = []
    for i in range(n):
        context = rclpy.Context()
        rclpy.init(context=context)
        nodes.append(rclpy.create_node(f'participant_{i:02d}', context=context))
    end = time.monotonic() + timeout
    while True:
        seen = [sum(name.startswith('participant_') for name in node.get_node_names()) for node in nodes]
        if min(seen) == n or time.monotonic() > end:
            break
        time.sleep(0.2)
    print(json.dumps(seen))
    for node in nodes:
        context = node.context
        node.destroy_node()
        rclpy.shutdown(context=context)


if __name__ == '__main__':
    main(int(sys.argv[1]), float(sys.argv[2]))
