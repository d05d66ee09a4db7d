"""A third-party individual-strategy node that knows nothing of il but the contract: it asks its skill node
to intercept every cycle. Used to show that `il match --<side>-individual cmd:...` swaps a layer.

    external_individual.py SIDE UNUM [TOPIC]

TOPIC (default: skill, the contract's) is the name under /SIDE/pUNUM/ it publishes its requests on: another
name plays a third-party node with a bug, whose requests never reach the skill node."""
import json
import sys

import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import String


def main():
    side, unum = sys.argv[1], int(sys.argv[2])
    topic = sys.argv[3] if len(sys.argv) > 3 and not sys.argv[3].startswith('--') else 'skill'
    rclpy.init(args=sys.argv)
    node = rclpy.create_node('individual', namespace=f'/{side}/p{unum}')
    pub = node.create_publisher(String, f'/{side}/p{unum}/{topic}', QoSProfile(depth=5))

    def on_percept(msg):
        cycle = json.loads(msg.data)['cycle']
        pub.publish(String(data=json.dumps({'v': 1, 'type': 'SkillRequest', 'cycle': cycle, 'skill': 'intercept',
                                            'args': {}})))
    node.create_subscription(String, f'/{side}/p{unum}/percept', on_percept,
                             QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT))
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass
    rclpy.try_shutdown()


if __name__ == '__main__':
    main()
