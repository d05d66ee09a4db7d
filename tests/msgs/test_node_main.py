"""node_main.close: a node that every il process spins under the EventsExecutor leaves the ROS graph when it is
closed, not only when rclpy shuts down."""
import time

import pytest

rclpy = pytest.importorskip('rclpy')
from std_msgs.msg import String  # noqa: E402

from il_msgs_py import node_main  # noqa: E402

TOPIC = '/il_test/node_main_close'


def test_close_takes_a_spun_node_off_the_graph(ros_domain):
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain)
    try:
        leaving = rclpy.create_node('leaving', context=context)
        leaving.create_subscription(String, TOPIC, lambda _msg: None, 10)
        watch = rclpy.create_node('watch', context=context)
        ex = node_main.executor(leaving)
        ex.spin_once(timeout_sec=0.05)
        assert watch.count_subscribers(TOPIC) == 1

        node_main.close(leaving, ex)

        deadline = time.monotonic() + 5.0
        while watch.count_subscribers(TOPIC) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert watch.count_subscribers(TOPIC) == 0
        assert 'leaving' not in watch.get_node_names()
        watch.destroy_node()
    finally:
        context.try_shutdown()
