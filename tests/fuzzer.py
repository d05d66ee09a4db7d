"""Publishes garbage on the given topics as fast as it can for a while: random text, random JSON, messages of
another schema version, oversized ones, and well-formed ones full of NaN. Prints {topic: sent} as JSON."""
import json
import random
import sys
import time

import rclpy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String

from il_msgs_py import node_main
from il_msgs_py.qos import topic_qos

TEMPLATES = {   # a well-formed message of each topic's type, to break in the ways above
    'percept': {'type': 'Percept', 'cycle': 5, 'side': 'left', 'unum': 1, 'play_mode': 'play_on',
                'body': {'stamina': 8000, 'effort': 1, 'recovery': 1, 'capacity': 1, 'speed': 0, 'speed_dir': 0,
                         'head_angle': 0, 'view_width': 'normal', 'counts': {}}, 'see': None, 'hear': []},
    'skill': {'type': 'SkillRequest', 'cycle': 5, 'skill': 'go_to', 'args': {'x': 1.0, 'y': 2.0}, 'say': 'Fdefensive'},
    'command': {'type': 'Command', 'cycle': 5, 'body': {'kind': 'dash', 'power': 100.0, 'direction': 0.0}},
    'strategy': {'type': 'TeamStrategy', 'cycle': 5, 'side': 'left', 'formation': 'offensive', 'captain': 1,
                 'decided': 5},
}


def garbage(kind: str, rng: random.Random) -> str:
    pick = rng.randrange(5)
    if pick == 0:
        return ''.join(chr(rng.randrange(1, 0x2FF)) for _ in range(rng.randrange(0, 200)))
    if pick == 1:
        return json.dumps(rng.choice([[1, 2], {'v': 1}, 'x', 3.5, None, {'v': 1, 'type': 'Percept'}]))
    doc = dict(TEMPLATES[kind], v=1)
    if pick == 2:
        doc['v'] = rng.choice([0, 2, 99, '1', None])
    elif pick == 3:
        doc['padding'] = 'x' * 70000
    else:
        doc['cycle'] = float('nan')
        for key in ('args', 'body'):
            if isinstance(doc.get(key), dict):
                doc[key] = {k: float('nan') if isinstance(v, (int, float)) else v for k, v in doc[key].items()}
    return json.dumps(doc)


def main():
    seconds = float(sys.argv[1])
    topics = sys.argv[2:]          # name=kind, kind one of TEMPLATES or clock
    rclpy.init()
    node = rclpy.create_node('fuzzer')
    rng = random.Random(0)
    pubs = {}
    for item in topics:
        name, kind = item.split('=')
        pubs[name] = (kind, node.create_publisher(Clock if kind == 'clock' else String, name,
                                                  topic_qos(kind)))
    sent = {name: 0 for name in pubs}
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        for name, (kind, pub) in pubs.items():
            if kind == 'clock':
                msg = Clock()
                msg.clock.sec = rng.randrange(0, 2 ** 31)
                pub.publish(msg)
            else:
                pub.publish(String(data=garbage(kind, rng)))
            sent[name] += 1
        time.sleep(0.002)
    print(json.dumps(sent))
    node_main.shut_down([node], None)     # as every il node ends: a teardown that hangs ends the process


if __name__ == '__main__':
    main()
