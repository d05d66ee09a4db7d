"""Several nodes in one process, behind one executor: what `il match --group` starts in place of a process a
node. The nodes keep their names, namespaces, parameters and topics, so the ROS graph (`ros2 node list`, `ros2
topic echo`) is the same as with a process each; what goes is each process's own DDS participant, executor and
threads, which on two cores cost more than the nodes' work (bench/README.md).

    python -m il_msgs_py.host MODULE:CLASS [--ros-args ARGS... --] [MODULE:CLASS [--ros-args ARGS... --]]...
    ros2 run il_msgs_py node_host   (the same arguments)

Each CLASS is an rclpy Node subclass built as CLASS(cli_args=its own --ros-args..., use_global_arguments=False):
its remappings (`-r __node:=... -r __ns:=...`) and parameters (`-p name:=value`) are its alone. A class that
lists START_ERRORS has them said in one line at start-up (exit code 1), as its own process would
(il_msgs_py.node_main.host); a bad host argument is one line and exit code 2."""
from __future__ import annotations

import importlib
import sys

from rclpy.node import Node

from . import node_main

PROG = 'il_msgs_py host'


class HostArgumentError(ValueError):
    pass


def parse(argv: list[str]) -> list[tuple[str, list[str]]]:
    """(MODULE:CLASS, its --ros-args ... list) for each node named in argv; a `--ros-args` section runs to
    its `--` or to the end."""
    nodes: list[tuple[str, list[str]]] = []
    i = 0
    while i < len(argv):
        target = argv[i]
        module, _, cls = target.partition(':')
        if not module or not cls or target.startswith('-'):
            raise HostArgumentError(f'expected MODULE:CLASS, got {target!r}')
        i += 1
        ros: list[str] = []
        if i < len(argv) and argv[i] == '--ros-args':
            end = argv.index('--', i) if '--' in argv[i:] else len(argv)
            ros, i = argv[i:end], end + 1
        nodes.append((target, ros))
    if not nodes:
        raise HostArgumentError('names no node to run: MODULE:CLASS [--ros-args ... --]...')
    return nodes


def node_class(target: str) -> type:
    """The Node subclass that MODULE:CLASS names."""
    module, _, name = target.partition(':')
    try:
        cls = getattr(importlib.import_module(module), name)
    except ImportError as e:
        raise HostArgumentError(f'{target}: cannot import {module}: {e}') from None
    except AttributeError:
        raise HostArgumentError(f'{target}: {module} has no {name}') from None
    if not (isinstance(cls, type) and issubclass(cls, Node)):
        raise HostArgumentError(f'{target}: not an rclpy Node class')
    return cls


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    try:
        nodes = [(node_class(target), target, {'cli_args': ros, 'use_global_arguments': False})
                 for target, ros in parse(argv)]
    except HostArgumentError as e:
        print(f'{PROG}: {e}', file=sys.stderr)
        return 2
    # no global ROS arguments: each node's own are in its cli_args
    return node_main.host(nodes, args=[PROG])


if __name__ == '__main__':
    sys.exit(main())
