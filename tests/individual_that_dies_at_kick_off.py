"""A third-party individual-strategy node that makes its node and exits with code 3 once il match watches
/world: every node is up then, and the simulator is about to play cycle 0. A layer that dies before the match
begins, after il match has seen it in the ROS graph.

    individual_that_dies_at_kick_off.py SIDE UNUM"""
import sys

import rclpy


def main():
    side, unum = sys.argv[1], int(sys.argv[2])
    rclpy.init(args=sys.argv)
    node = rclpy.create_node('individual', namespace=f'/{side}/p{unum}')
    while node.count_subscribers('/world') == 0:
        rclpy.spin_once(node, timeout_sec=0.05)
    print('giving up at kick-off', flush=True)
    sys.exit(3)


if __name__ == '__main__':
    main()
