"""rclpy QoS profiles for the contract's QOS table (ROS-side; contract.py stays ROS-free)."""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from .contract import QOS, TOPICS

_RELIABILITY = {'reliable': ReliabilityPolicy.RELIABLE, 'best_effort': ReliabilityPolicy.BEST_EFFORT}
_DURABILITY = {'volatile': DurabilityPolicy.VOLATILE, 'transient_local': DurabilityPolicy.TRANSIENT_LOCAL}


def qos_profile(qos_name: str) -> QoSProfile:
    """The profile named qos_name in contract.QOS."""
    spec = QOS[qos_name]
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=spec.depth,
                      reliability=_RELIABILITY[spec.reliability], durability=_DURABILITY[spec.durability])


def topic_qos(topic_key: str) -> QoSProfile:
    """The profile of the topic keyed topic_key in contract.TOPICS, e.g. topic_qos('percept')."""
    return qos_profile(TOPICS[topic_key].qos_name)
