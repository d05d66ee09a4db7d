"""The main() every il player-side node shares: init, spin until Ctrl-C, clean exit, clear start-up errors."""
from __future__ import annotations

import sys

import rclpy
import rclpy.clock
from rclpy.executors import ExternalShutdownException


def run(make_node, prog: str, fatal: tuple = (), args=None) -> int:
    """Build the node with make_node() and spin it. A `fatal` error at start-up (a missing weights file, a
    broken formation file) is one line on stderr and exit code 1; a bad parameter (ValueError) exit code 2.
    On the way out the node's count of refused messages (its `rejections`, if it has one) is logged."""
    rclpy.init(args=args)
    node = None
    try:
        node = make_node()
        rclpy.spin(node)
    except fatal as e:
        print(f'{prog}: {e}', file=sys.stderr)
        return 1
    except ValueError as e:
        print(f'{prog}: bad parameter: {e}', file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            if hasattr(node, 'rejections'):
                node.get_logger().info(node.rejections.summary())
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


# Player nodes' timers run on wall time: with use_sim_time the ROS clock stops whenever the simulator waits or
# is gone, and noticing that it is gone is what the staleness timer is for.
WALL = rclpy.clock.Clock(clock_type=rclpy.clock.ClockType.STEADY_TIME)
STALE_S = 0.75          # no percept for this long (wall time): the simulator is gone or the world model stale


class SayOnce:
    """Log a warning the first time a key comes up; `forget` lets it be said again (a condition that ended)."""

    def __init__(self, log):
        self.log = log
        self.said: set[str] = set()

    def __call__(self, key: str, text: str) -> None:
        if key not in self.said:
            self.said.add(key)
            self.log(text + ' (said once)')

    def forget(self, key: str) -> None:
        self.said.discard(key)
