"""What every il node shares: init with Ctrl-C as a stop event, the executor, spin until stopped, clean exit,
clear start-up errors."""
from __future__ import annotations

import gc
import signal
import sys
import threading

import rclpy
import rclpy.clock
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.signals import SignalHandlerOptions

# a parameter a node refuses: a value out of range (ValueError) or of the wrong type for its declaration
# (rclpy's InvalidParameterTypeException, e.g. `-p half_time:=1.5`, or `-p cycle_period:=1` for a double)
BAD_PARAMETER = (ValueError, ParameterException)
RCLError = _rclpy.RCLError


def run(make_node, prog: str, fatal: tuple = (), args=None) -> int:
    """Build the node with make_node() and spin it. A `fatal` error at start-up (a missing weights file, a
    broken formation file) is one line on stderr and exit code 1; a BAD_PARAMETER, or arguments rcl cannot
    parse, exit code 2.
    On the way out the node's count of refused messages (its `rejections`, if it has one) and of the waits
    for its inputs that ran out (its `inputs`) are logged."""
    stop = init_node_process(args, prog)
    node = ex = None
    try:
        node = make_node()
        settle()
        ex = executor(node)
        spin(ex, stop)
    except fatal as e:
        print(f'{prog}: {e}', file=sys.stderr)
        return 1
    except BAD_PARAMETER as e:
        print(f'{prog}: bad parameter: {e}', file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            if hasattr(node, 'rejections'):
                node.get_logger().info(node.rejections.summary())
            if hasattr(node, 'inputs'):
                node.get_logger().info(f'waits for inputs that ran out: {node.inputs.timeouts}')
            close(node, ex)
        rclpy.try_shutdown()
    return 0


def init(args=None) -> threading.Event:
    """rclpy.init, with Ctrl-C (SIGINT) and SIGTERM setting the returned event instead of raising
    KeyboardInterrupt: under the EventsExecutor a callback runs inside C++, where a KeyboardInterrupt raised
    in it would be logged as the callback's fatal error instead of reaching main(). Spin loops look at the
    event between spins (at most 0.1 s apart)."""
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    return stop


def init_node_process(args, prog: str) -> threading.Event:
    """init() for a node's main(): command-line arguments rcl cannot parse (`-p policy:=fixed:`, which YAML
    reads as a map) are one line on stderr and exit code 2, not rclpy's traceback."""
    try:
        return init(args)
    except RCLError as e:
        print(f'{prog}: {e}', file=sys.stderr)
        raise SystemExit(2) from None


def settle() -> None:
    """Call once start-up is over: the objects made so far (rclpy, numpy, the weights: some 30,000) go to the
    collector's permanent generation, so that its full collections, which the garbage of a cycle's messages
    triggers now and then, no longer walk them all (7 ms here, a late command's worth in real-time mode)."""
    gc.collect()
    gc.freeze()


def executor(node) -> EventsExecutor:
    """The executor every il node spins: rclpy's EventsExecutor (C++), which takes each message as its event
    comes instead of rebuilding a wait set over every entity at each spin. A player's nodes spend ~40% less
    CPU per cycle with it (bench/README.md), which is what a 47-process match on two cores is bound by."""
    ex = EventsExecutor(context=node.context)
    ex.add_node(node)
    return ex


def spin(ex: EventsExecutor, stop: threading.Event) -> None:
    """Spin until shutdown or `stop`, in spin_once steps: the Jazzy wheels' EventsExecutor.spin() busy-loops
    here without running a callback or letting another thread run (seen on this machine; spin_once works)."""
    while rclpy.ok() and not stop.is_set():
        ex.spin_once(timeout_sec=0.1)


def close(node, ex: EventsExecutor | None) -> None:
    """Destroy the node, its executor first. The EventsExecutor keeps the entities of a node it spins in use, and
    destroy_node() leaves a node in use standing: the node stays on the graph, its subscriptions still taking
    DDS events, until rclpy's shutdown finalises it in the middle of tearing logging down (where il match hung
    now and then). Shutting the executor down first lets destroy_node() take it off the graph there and then."""
    if ex is not None:
        ex.shutdown()
    node.destroy_node()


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


class CycleInputs:
    """The cycle-stamped messages a node takes from other nodes, and the wait for the ones a percept needs.

    In sync mode the simulator steps only when every command is in, so a match is reproducible as long as each
    node acts on a percept only once every input that cycle depends on has arrived: the skill node on this
    cycle's skill request, the individual and captain nodes on the command of the cycle before (to replay it
    in their world models) and the individual node on the team strategy of the cycle before. `wait(percept,
    needs)` calls `on_ready(percept)` as soon as each needed stream has a message of at least the cycle named,
    or after `timeout_s` of wall time, or when the next percept comes first. A stream is only waited for while
    something publishes on it (a matched publisher), and not again after a timeout until its next message: a
    dead node costs one timeout, not one per cycle. A wait that runs out is counted (`timeouts`, logged as the
    node exits and read by il match) and the first one of each stream is logged with its cycle: from there on
    a sync-mode match may differ from another with the same seed. In real-time mode the same wait keeps a node
    from acting on the last cycle's input."""

    KEEP = 8            # messages kept per stream (a few cycles back)

    def __init__(self, node, timeout_s: float, on_ready):
        if not timeout_s > 0:
            raise ValueError(f'input_timeout must be > 0 s, got {timeout_s}')
        self.on_ready = on_ready
        self.timeout_s = timeout_s
        self.say_once = SayOnce(node.get_logger().warning)
        self.streams: dict[str, dict[int, object]] = {}
        self.subscriptions = {}
        self.live: dict[str, bool] = {}
        self.timeouts: dict[str, int] = {}      # per stream: waits that ran out
        self.waiting = None                     # the percept waiting for its inputs
        self.needs: dict[str, int] = {}
        self.timer = node.create_timer(timeout_s, self._timed_out, clock=WALL)
        self.timer.cancel()

    def add(self, name: str, subscription) -> None:
        self.streams[name], self.subscriptions[name] = {}, subscription
        self.live[name], self.timeouts[name] = True, 0

    def put(self, name: str, cycle: int, message) -> None:
        stream = self.streams[name]
        stream[cycle] = message
        if len(stream) > self.KEEP:
            del stream[min(stream)]
        self.live[name] = True
        if self.waiting is not None and self._satisfied():
            self._fire()

    def latest(self, name: str, at_most: int):
        """The message of the stream with the highest cycle not above `at_most`, or None."""
        cycles = [c for c in self.streams[name] if c <= at_most]
        return self.streams[name][max(cycles)] if cycles else None

    def flush(self) -> None:
        """Act now on a percept still waiting, as on a timeout (a newer percept has come)."""
        if self.waiting is not None:
            self._timed_out()

    def wait(self, percept, needs: dict[str, int]) -> None:
        self.flush()
        self.waiting = percept
        self.needs = {name: c for name, c in needs.items()
                      if self.live[name] and self.subscriptions[name].get_publisher_count() > 0}
        if self._satisfied():
            self._fire()
        else:
            self.timer.reset()

    def _satisfied(self) -> bool:
        return all(max(self.streams[name], default=-1) >= c for name, c in self.needs.items())

    def _timed_out(self) -> None:
        if self.waiting is None:
            return
        for name, c in self.needs.items():
            if max(self.streams[name], default=-1) < c:
                self.live[name] = False
                self.timeouts[name] += 1
                self.say_once(name, f'no {name} of cycle {c} in time ({self.timeout_s} s, or the next percept '
                              f'first): acting without it; a sync-mode match may differ from here on from '
                              f'another with the same seed (further ones are counted)')
        self._fire()

    def _fire(self) -> None:
        self.timer.cancel()
        percept, self.waiting = self.waiting, None
        self.on_ready(percept)
