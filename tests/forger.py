"""An attacker on the DDS domain without the player's key: for `seconds` it publishes commands for one
player with a wrong tag, without a tag, and replays of that player's own (signed) commands it overhears."""
import sys
import time

import rclpy
from rclpy.qos import QoSProfile
from std_msgs.msg import String

from il_msgs_py import contract, node_main
from il_msgs_py.messages import Command, Turn
from il_msgs_py.qos import topic_qos


def main():
    side, unum, seconds = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
    rclpy.init()
    node = rclpy.create_node('forger')
    topic = contract.command_topic(side, unum)
    pub = node.create_publisher(String, topic, topic_qos('command'))
    overheard = []
    # deep enough that its own forgeries (it hears them too) never push the genuine commands out
    node.create_subscription(String, topic, lambda m: overheard.append(m), QoSProfile(depth=500))
    end, cycle = time.monotonic() + seconds, 0
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.02)
        for m in overheard:
            try:
                cmd = Command.decode(m)
            except ValueError:
                continue
            if cmd.tag is None or cmd.tag == 'f' * 64:
                continue            # one of ours
            cycle = max(cycle, cmd.cycle)
            pub.publish(m)          # a replay of a genuine, signed command
        overheard.clear()
        pub.publish(Command(cycle=cycle, body=Turn(90.0), tag='f' * 64).encode())
        pub.publish(Command(cycle=cycle, body=Turn(-90.0)).encode())
        time.sleep(0.005)
    node_main.shut_down([node], None)     # as every il node ends: a teardown that hangs ends the process


if __name__ == '__main__':
    main()
