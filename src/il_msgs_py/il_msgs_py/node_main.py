"""What every il node shares: init with Ctrl-C as a stop event, the executor, spin until stopped, clean exit,
clear start-up errors."""
from __future__ import annotations

import collections
import faulthandler
import gc
import math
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

from . import contract
from .rejections import Rejections

# a parameter a node refuses: a value out of range (ValueError) or of the wrong type for its declaration
# (rclpy's InvalidParameterTypeException, e.g. `-p half_time:=1.5`, or `-p cycle_period:=1` for a double)
BAD_PARAMETER = (ValueError, ParameterException)
RCLError = _rclpy.RCLError


def run(node_class, prog: str, args=None) -> int:
    """Build one node, node_class(), and spin it: a node process's main()."""
    return host([(node_class, prog, {})], args)


def host(nodes: list[tuple[type, str, dict]], args=None) -> int:
    """Build every node, node_class(**options) for each (node_class, prog, options), and spin them all behind
    one executor until Ctrl-C or SIGTERM. An error the class lists in its START_ERRORS (a missing weights file,
    a broken formation file) while a node is built is one line on stderr, `prog: error`, and exit code 1; a
    BAD_PARAMETER, or arguments rcl cannot parse, exit code 2. Only start-up is judged so: an error while the
    nodes run is a bug, and goes out as its traceback (exit code 1), not as a bad parameter.
    On the way out each node's count of refused messages (its `rejections`, if it has one) and of the waits
    for its inputs that ran out (its `inputs`) are logged, in its own logger's name."""
    stop = init_node_process(args, nodes[0][1])
    built, ex = [], None
    try:
        for node_class, prog, options in nodes:
            try:
                built.append(node_class(**options))
            except getattr(node_class, 'START_ERRORS', ()) as e:
                print(f'{prog}: {e}', file=sys.stderr)
                return 1
            except BAD_PARAMETER as e:
                print(f'{prog}: bad parameter: {e}', file=sys.stderr)
                return 2
        settle()
        ex = executor(*built)
        spin(ex, stop)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for node in built:
            if hasattr(node, 'rejections'):
                node.get_logger().info(node.rejections.summary())
            if hasattr(node, 'inputs'):
                node.get_logger().info(f'waits for inputs that ran out: {node.inputs.timeouts}')
        shut_down(built, ex)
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


def executor(*nodes) -> EventsExecutor:
    """The executor every il node spins: rclpy's EventsExecutor (C++), which takes each message as its event
    comes instead of rebuilding a wait set over every entity at each spin. A player's nodes spend ~40% less
    CPU per cycle with it (bench/README.md), which is what a 47-process match on two cores is bound by."""
    ex = EventsExecutor(context=nodes[0].context)
    for node in nodes:
        ex.add_node(node)
    return ex


def spin(ex: EventsExecutor, stop: threading.Event) -> None:
    """Spin until shutdown or `stop`, in spin_once steps: the Jazzy wheels' EventsExecutor.spin() busy-loops
    here without running a callback or letting another thread run (seen on this machine; spin_once works)."""
    while rclpy.ok() and not stop.is_set():
        ex.spin_once(timeout_sec=0.1)


def close(nodes: list, ex: EventsExecutor | None) -> None:
    """Destroy the nodes, their executor first. The EventsExecutor keeps the entities of a node it spins in use, and
    destroy_node() leaves a node in use standing: the node stays on the graph, its subscriptions still taking
    DDS events, until rclpy's shutdown finalises it in the middle of tearing logging down (where il match hung
    now and then). Shutting the executor down first lets destroy_node() take it off the graph there and then."""
    if ex is not None:
        ex.shutdown()
    for node in nodes:
        node.destroy_node()


# Fast DDS 2.14 can deadlock tearing a participant down while many others leave at once
# (eProsima/Fast-DDS#6502, open): a receive thread, removing a departed participant's endpoint, holds the PDP
# mutex and waits for the event thread; the event thread, checking participants' liveliness, waits for that
# mutex; the main thread, destroying a writer, waits for the event thread. Seen in il match's process and in
# the simulator's at the end of an 11 v 11 match (47 participants leaving), about once in a few hundred matches.
SHUTDOWN_TIMEOUT_S = 20.0


def shut_down(nodes: list, ex: EventsExecutor | None) -> None:
    """close() the nodes (of which there may be none) and shut rclpy down. A teardown that hangs SHUTDOWN_TIMEOUT_S
    ends the process instead (exit code 1, every thread's traceback on stderr): by then its work is done and
    said, and a process that never exits would hold up whoever waits for it (il match, for the simulator)."""
    # faulthandler's watchdog is a C thread: it fires even while the main thread waits inside C++
    faulthandler.dump_traceback_later(SHUTDOWN_TIMEOUT_S, exit=True)
    close(nodes, ex)
    rclpy.try_shutdown()
    faulthandler.cancel_dump_traceback_later()


def wall_clock() -> rclpy.clock.Clock:
    """A steady clock of its own, for one timer. Player nodes' timers run on wall time: with use_sim_time the
    ROS clock stops whenever the simulator waits or is gone, and noticing that it is gone is what the staleness
    timer is for. A clock a timer, not one a process: rclpy's EventsExecutor looks at every timer of a clock
    whenever one of them fires or is reset (events_executor/timers_manager.cpp), and a player node resets the
    timer of its wait every cycle, so a host of a side's 23 nodes (il_msgs_py.host) on one clock would look at
    some 50 timers some 50 times a cycle; the executor also warns on stdout from 8 timers a clock."""
    return rclpy.clock.Clock(clock_type=rclpy.clock.ClockType.STEADY_TIME)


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


def cycle_inputs(node, sync_timeout_s: float, on_ready, *, simulator_waits: bool, on_turn=None) -> CycleInputs:
    """Declare a player node's `mode` (sync | realtime, as the simulator's) and `input_timeout` (wall s; by
    default `sync_timeout_s` in sync mode and contract.REALTIME_INPUT_TIMEOUT_S in real time) and make the
    node's CycleInputs with them. `simulator_waits`: the simulator's next cycle waits for this node (for its
    command, or for the request its skill node waits for), so that a newer percept ends a wait in sync mode
    too (CycleInputs)."""
    node.declare_parameter('mode', 'sync')
    mode = contract.check_mode(node.get_parameter('mode').value)
    node.declare_parameter('input_timeout', sync_timeout_s if mode == 'sync' else contract.REALTIME_INPUT_TIMEOUT_S)
    return CycleInputs(node, float(node.get_parameter('input_timeout').value), on_ready, on_turn=on_turn,
                       newer_percept_ends_wait=mode == 'realtime' or simulator_waits,
                       rejections=getattr(node, 'rejections', None))


class CycleInputs:
    """The cycle-stamped messages a node takes from other nodes, and the wait for the ones a percept needs.

    In sync mode the simulator steps only when every command is in, so a match is reproducible as long as each
    node acts on a percept only once every input that cycle depends on has arrived: the skill node on this
    cycle's skill request, the individual and captain nodes on the command of the cycle before (to replay it
    in their world models) and the individual node on the team strategy of the cycle before. `wait(percept,
    needs)` calls `on_turn(percept)` when the percept's turn comes, then `on_ready(percept)` as soon as each
    needed stream has a message of at least the cycle named, or after `timeout_s` of wall time. A stream is
    only waited for while something publishes on it (a matched publisher), and not again after a timeout until
    its next message: a dead node costs one timeout, not one per cycle. A wait that runs out is counted
    (`timeouts`, logged as the node exits and read by il match) and the first one of each stream is logged
    with its cycle: from there on a sync-mode match may differ from another with the same seed.

    A percept that comes while another waits either waits its turn (a queue) or ends the other's wait, which
    then counts as run out (`newer_percept_ends_wait`). A captain in sync mode queues: the simulator does not
    wait for it, and DDS keeps no order between topics (after a stall a captain got its next percept before
    its player's command of the cycle before, measured), so acting without that command would make the match
    differ from its seed's. The skill and individual-strategy nodes end the wait: the simulator sends the next
    percept only once their player's command is in or its own wait for it has run out, so a newer percept
    means the match is no longer its seed's already, and a queue would only leave the player further and
    further behind a simulator that has stopped waiting for it. In real time every node ends the wait: acting
    late is worse than acting without. A message stamped more than AHEAD cycles beyond the newest percept is
    refused (counted in the node's rejections as `<stream>:cycle_ahead`)."""

    KEEP = 8            # messages kept per stream (a few cycles back)
    # A message stamped more cycles than this beyond the newest percept cannot come from a node acting on a
    # percept (every node gets each cycle's percept at about the same time; in sync mode the others are at most
    # one cycle ahead): it is refused (counted), so that a forged or broken stamp neither ends every later wait
    # at once nor pushes the genuine messages out of the stream.
    AHEAD = KEEP

    def __init__(self, node, timeout_s: float, on_ready, on_turn=None, newer_percept_ends_wait: bool = False,
                 rejections: Rejections | None = None):
        if not 0 < timeout_s < math.inf:
            raise ValueError(f'input_timeout must be a number of seconds > 0, got {timeout_s}')
        self.on_ready, self.on_turn = on_ready, on_turn
        self.timeout_s = timeout_s
        self.newer_percept_ends_wait = newer_percept_ends_wait
        self.say_once = SayOnce(node.get_logger().warning)
        self.streams: dict[str, dict[int, object]] = {}
        self.subscriptions = {}
        self.live: dict[str, bool] = {}
        self.timeouts: dict[str, int] = {}      # per stream: waits that ran out
        self.rejections = rejections or Rejections(node.get_logger().warning)
        self.newest: int | None = None          # the cycle of the percept that came last
        self.waiting = None                     # the percept waiting for its inputs
        self.needs: dict[str, int] = {}
        self.queued: collections.deque = collections.deque()    # (percept, needs) whose turn is to come
        self.timer = node.create_timer(timeout_s, self._timed_out, clock=wall_clock())
        self.timer.cancel()

    def add(self, name: str, subscription) -> None:
        self.streams[name], self.subscriptions[name] = {}, subscription
        self.live[name], self.timeouts[name] = True, 0

    def put(self, name: str, cycle: int, message) -> None:
        if self.newest is not None and cycle > self.newest + self.AHEAD:
            self.rejections.reject(name, 'cycle_ahead', f'cycle {cycle}, {cycle - self.newest} cycles beyond the '
                                   f'newest percept')
            return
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

    def wait(self, percept, needs: dict[str, int]) -> None:
        if self.newest is None:     # the first percept: what came before it is judged now
            for name, stream in self.streams.items():
                for cycle in [c for c in stream if c > percept.cycle + self.AHEAD]:
                    del stream[cycle]
                    self.rejections.reject(name, 'cycle_ahead', f'cycle {cycle}, beyond the first percept')
        self.newest = percept.cycle
        if self.waiting is not None and self.newer_percept_ends_wait:
            self._timed_out()
        self.queued.append((percept, needs))
        if self.waiting is None:
            self._next()

    def _satisfied(self) -> bool:
        return all(max(self.streams[name], default=-1) >= c for name, c in self.needs.items())

    def _timed_out(self) -> None:
        if self.waiting is None:
            return
        for name, c in self.needs.items():
            if max(self.streams[name], default=-1) < c:
                self.live[name] = False
                self.timeouts[name] += 1
                self.say_once(name, f'no {name} of cycle {c} in time ({self.timeout_s} s'
                              + (', or the next percept first' if self.newer_percept_ends_wait else '')
                              + '): acting without it; a sync-mode match may differ from here on from '
                              'another with the same seed (further ones are counted)')
        self._fire()

    def _fire(self) -> None:
        """Act on the waiting percept, then on to the next one queued."""
        self._act()
        self._next()

    def _act(self) -> None:
        self.timer.cancel()
        percept, self.waiting = self.waiting, None
        self.on_ready(percept)

    def _next(self) -> None:
        """Begin the waits of the queued percepts in turn, acting on each whose inputs are in already."""
        while self.waiting is None and self.queued:
            percept, needs = self.queued.popleft()
            if self.on_turn is not None:
                self.on_turn(percept)
            self.waiting = percept
            self.needs = {name: c for name, c in needs.items()
                          if self.live[name] and self.subscriptions[name].get_publisher_count() > 0}
            if self._satisfied():
                self._act()
        if self.waiting is not None:
            self.timer.reset()
