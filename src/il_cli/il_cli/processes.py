"""Start ROS 2 nodes as OS processes, watch them, and stop every one of them, with whatever it started, by its
process group."""
from __future__ import annotations

import ast
import os
import re
import signal
import subprocess
import sys
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

# the counts every il node logs as it exits (il_msgs_py.node_main.host), after its logger's name
_ACCEPTED = r": accepted (\{[^}]*\}); rejected"
_RAN_OUT = r": waits for inputs that ran out: (\{[^}]*\})"


@dataclass
class NodeProcess:
    name: str                      # fully qualified node name, e.g. /left/p1/chase; a host's: /left, /left/p1
    argv: list[str]
    log_path: Path
    nodes: tuple[str, ...] = ()    # the nodes it runs: (name,) for a process of one node
    popen: subprocess.Popen | None = None
    reported: bool = False         # its exit was already reported

    def __post_init__(self):
        self.nodes = self.nodes or (self.name,)

    def describe(self) -> str:
        """`node /left/p1/skills`, or for a host `/left (23 nodes)`."""
        return f'node {self.name}' if self.nodes == (self.name,) else f'{self.name} ({len(self.nodes)} nodes)'

    def tail(self, lines: int = 5) -> list[str]:
        try:
            with open(self.log_path, errors='replace') as f:
                return list(deque(f, maxlen=lines))
        except OSError:
            return []

    def inputs_taken(self, node: str) -> dict[str, int] | None:
        """The messages `node` (one this process runs) took per input topic, from the summary every il node
        logs as it exits (il_msgs_py.rejections: "[left.p1.skills]: accepted {'percept': 300, 'skill': 0};
        ..."), the last one in the log; None for a node that logged none (an external node, one killed)."""
        return self._last_counts(_ACCEPTED, node)

    def waits_ran_out(self, node: str) -> dict[str, int] | None:
        """Per input, the waits for it that ran out (il_msgs_py.node_main.CycleInputs), as `node` logged
        them on exit, the last time in the log; None as for inputs_taken."""
        return self._last_counts(_RAN_OUT, node)

    def _last_counts(self, counts: str, node: str) -> dict[str, int] | None:
        logger = node.strip('/').replace('/', '.')       # rclpy's logger name of the node
        pattern = re.compile(r'\[' + re.escape(logger) + r'\]' + counts)
        try:
            with open(self.log_path, errors='replace') as f:
                found = [m for m in map(pattern.search, f) if m]
        except OSError:
            return None
        if not found:
            return None
        try:
            counts = ast.literal_eval(found[-1].group(1))
        except (ValueError, SyntaxError):
            return None
        return counts if isinstance(counts, dict) else None


def python_node(module: str, node_name: str, namespace: str, params: dict) -> list[str]:
    """argv that runs `module`'s main() as a ROS 2 node with a name, namespace and parameters."""
    return [sys.executable, '-m', module, *ros_arguments(node_name, namespace, params)]


def ros_arguments(node_name: str, namespace: str, params: dict) -> list[str]:
    argv = ['--ros-args', '-r', f'__node:={node_name}']
    if namespace:
        argv += ['-r', f'__ns:={namespace}']
    for key, value in params.items():
        if isinstance(value, bool):
            value = 'true' if value else 'false'
        argv += ['-p', f'{key}:={value}']
    return argv


@dataclass(frozen=True)
class NodeSpec:
    """A built-in node: `target` MODULE:CLASS (MODULE's main() runs CLASS alone), name, namespace, parameters."""
    name: str                      # fully qualified
    target: str
    node_name: str
    namespace: str
    params: dict

    def argv(self) -> list[str]:
        """Its own process."""
        return python_node(self.target.partition(':')[0], self.node_name, self.namespace, self.params)


def host_argv(specs: list[NodeSpec]) -> list[str]:
    """One process that runs every node of `specs` behind one executor (il_msgs_py.host)."""
    argv = [sys.executable, '-m', 'il_msgs_py.host']
    for spec in specs:
        argv += [spec.target, *ros_arguments(spec.node_name, spec.namespace, spec.params), '--']
    return argv


@dataclass
class ProcessGroup:
    """Every process this run started. Each runs in its own session, so a Ctrl-C on the terminal reaches
    only us, and we stop the children ourselves, in order, each by its process group: the session's, which
    also holds what a wrapped command (`cmd:sh -c ...`, `cmd:ros2 run ...`) started."""

    log_dir: Path
    nodes: list[NodeProcess] = field(default_factory=list)

    def start(self, name: str, argv: list[str], env: dict | None = None, append: bool = False,
              nodes: tuple[str, ...] = ()) -> NodeProcess:
        """Start a node (or a host of `nodes`, il_msgs_py.host); append: a restart, whose log goes on after the
        dead one's (nothing recorded is lost). Its ROS log files go to log_dir/ros unless ROS_LOG_DIR is set
        (not one more file per process in ~/.ros/log: what they hold is in the node's own log too)."""
        self.log_dir.mkdir(parents=True, exist_ok=True)
        log_path = self.log_dir / (name.strip('/').replace('/', '.') + '.log')
        node = NodeProcess(name=name, argv=argv, log_path=log_path, nodes=nodes)
        env = dict(os.environ if env is None else env)
        env.setdefault('ROS_LOG_DIR', str((self.log_dir / 'ros').resolve()))
        with open(log_path, 'a' if append else 'w') as log:
            node.popen = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                          env=env, start_new_session=True)
        self.nodes.append(node)
        return node

    def restart(self, node: NodeProcess, grace_s: float = 2.0) -> NodeProcess:
        """Stop a live node's process group as stop_all does (SIGINT, SIGTERM, SIGKILL) and start it again, its
        log going on after the old one's; the old process's exit is not reported as a death (newly_dead)."""
        node.reported = True
        _stop([node], grace_s)
        node.popen.wait()
        return self.start(node.name, node.argv, append=True, nodes=node.nodes)

    def latest(self, node: str) -> NodeProcess | None:
        """The last process started to run `node` (a restarted node's former processes come before it)."""
        return next((n for n in reversed(self.nodes) if node in n.nodes), None)

    def last_processes(self) -> list[tuple[str, NodeProcess]]:
        """(node, the last process started to run it) for every node started: a restarted node's former
        processes are left out."""
        return list({node: process for process in self.nodes for node in process.nodes}.items())

    def newly_dead(self) -> list[NodeProcess]:
        """Processes that exited since the last call."""
        dead = []
        for node in self.nodes:
            if not node.reported and node.popen.poll() is not None:
                node.reported = True
                dead.append(node)
        return dead

    def alive(self) -> list[NodeProcess]:
        """The nodes whose process group still holds a process: the one started, or one it started."""
        return [n for n in self.nodes if _group_alive(n)]

    def interrupt(self, keep: NodeProcess) -> None:
        """SIGINT to the process group of every live node but `keep`, without waiting; stop_all then waits."""
        for node in self.alive():
            if node is not keep:
                _signal_group(node, signal.SIGINT)

    def stop_all(self, grace_s: float = 3.0) -> None:
        """SIGINT (the nodes exit cleanly on it), then SIGTERM, then SIGKILL, each to the process group of every
        node with a process left in it."""
        _stop(self.nodes, grace_s)
        for node in self.nodes:
            node.popen.wait()       # reaps each one started: _stop's SIGKILL left none running


def _stop(nodes: list[NodeProcess], grace_s: float) -> None:
    """SIGINT, then SIGTERM, then SIGKILL to the process group of each of `nodes` with a process left in it,
    waiting grace_s after the first and 2 s after the others, until none has."""
    for sig, wait in ((signal.SIGINT, grace_s), (signal.SIGTERM, 2.0), (signal.SIGKILL, 2.0)):
        alive = [n for n in nodes if _group_alive(n)]
        if not alive:
            return
        for node in alive:
            _signal_group(node, sig)
        end = time.monotonic() + wait
        while time.monotonic() < end and any(_group_alive(n) for n in alive):
            time.sleep(0.05)


def _group_alive(node: NodeProcess) -> bool:
    node.popen.poll()      # reaps the started process once it has exited: a zombie would count as alive
    return _signal_group(node, 0)


def _signal_group(node: NodeProcess, sig: int) -> bool:
    """sig to the node's process group (its session's: started with start_new_session, the group's id is the
    started process's PID); False when no process is left in it."""
    try:
        os.killpg(node.popen.pid, sig)
    except ProcessLookupError:
        return False
    return True
