"""node_main.close: a node that every il process spins under the EventsExecutor leaves the ROS graph when it is
closed, not only when rclpy shuts down; node_main.shut_down ends a process whose teardown hangs.
node_main.CycleInputs: the order a player node acts on its percepts in and which of its waits run out, whatever
order DDS brings its messages in."""
import math
import os
import subprocess
import sys
import time
from types import SimpleNamespace

import pytest

rclpy = pytest.importorskip('rclpy')
from std_msgs.msg import String  # noqa: E402

from il_msgs_py import contract, node_main  # noqa: E402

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

        node_main.close([leaving], ex)

        deadline = time.monotonic() + 5.0
        while watch.count_subscribers(TOPIC) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert watch.count_subscribers(TOPIC) == 0
        assert 'leaving' not in watch.get_node_names()
        watch.destroy_node()
    finally:
        context.try_shutdown()


# a process whose node's teardown hangs, as Fast DDS's deadlock does (node_main.SHUTDOWN_TIMEOUT_S)
HANGING_TEARDOWN = """
import time
from il_msgs_py import node_main
node_main.SHUTDOWN_TIMEOUT_S = 1.0
class NodeWhoseTeardownHangs:
    def destroy_node(self):
        time.sleep(60)
node_main.init()
node_main.shut_down([NodeWhoseTeardownHangs()], None)
print('shut_down returned')
"""


def test_a_teardown_that_hangs_ends_the_process_with_every_threads_traceback():
    t0 = time.monotonic()
    done = subprocess.run([sys.executable, '-c', HANGING_TEARDOWN], capture_output=True, text=True, timeout=30)
    assert time.monotonic() - t0 < 15                   # 1 s of watchdog, not the 60 s of the hang
    assert done.returncode == 1 and 'shut_down returned' not in done.stdout
    assert 'Timeout' in done.stderr and 'in destroy_node' in done.stderr, done.stderr


class FakeTimer:
    def __init__(self):
        self.running = False

    def reset(self):
        self.running = True

    def cancel(self):
        self.running = False


class FakeNode:
    """What CycleInputs asks of a node: a timer it fires by hand, a logger, publishers on every stream."""
    def __init__(self):
        self.timer, self.warnings = FakeTimer(), []

    def create_timer(self, _period, callback, clock):
        self.timer.fire = callback
        return self.timer

    def get_logger(self):
        return SimpleNamespace(warning=self.warnings.append)


def player_inputs(newer_percept_ends_wait: bool):
    """A captain's inputs (the command of the cycle before), recording the order of its turns and actions."""
    node, events = FakeNode(), []
    inputs = node_main.CycleInputs(node, 4.0, lambda p: events.append(('act', p.cycle)),
                                   on_turn=lambda p: events.append(('turn', p.cycle)),
                                   newer_percept_ends_wait=newer_percept_ends_wait)
    inputs.add('command', SimpleNamespace(get_publisher_count=lambda: 1))
    return node, inputs, events


def percept(cycle):
    return SimpleNamespace(cycle=cycle)


def test_in_sync_mode_a_percept_that_comes_first_waits_its_turn():
    """After a stall DDS may bring percept 6 before the command of cycle 4 that percept 5 waits for: percept 5
    still acts only once that command is in, then percept 6 begins its own wait, and no wait ran out."""
    node, inputs, events = player_inputs(newer_percept_ends_wait=False)
    inputs.put('command', 3, 'c3')
    inputs.wait(percept(5), {'command': 4})
    inputs.wait(percept(6), {'command': 5})
    assert events == [('turn', 5)] and node.timer.running
    inputs.put('command', 4, 'c4')
    assert events == [('turn', 5), ('act', 5), ('turn', 6)] and node.timer.running
    inputs.put('command', 5, 'c5')
    assert events[-1] == ('act', 6) and not node.timer.running
    assert inputs.timeouts == {'command': 0} and node.warnings == []


def test_in_sync_mode_percepts_queued_behind_a_wait_that_runs_out_all_act_in_order():
    node, inputs, events = player_inputs(newer_percept_ends_wait=False)
    inputs.put('command', 3, 'c3')
    inputs.wait(percept(5), {'command': 4})
    inputs.wait(percept(6), {'command': 5})
    inputs.wait(percept(7), {'command': 6})
    node.timer.fire()       # 4 s without the command of cycle 4: the stream is dead until its next message
    assert events == [('turn', 5), ('act', 5), ('turn', 6), ('act', 6), ('turn', 7), ('act', 7)]
    assert inputs.timeouts == {'command': 1} and not node.timer.running
    assert len(node.warnings) == 1 and 'no command of cycle 4 in time (4.0 s)' in node.warnings[0]


def test_in_real_time_a_newer_percept_ends_the_wait():
    """Percept 6 ends percept 5's wait, which ran out; percept 6 does not wait for a stream that ran out until
    its next message, and percept 7 waits again."""
    node, inputs, events = player_inputs(newer_percept_ends_wait=True)
    inputs.wait(percept(5), {'command': 4})
    inputs.wait(percept(6), {'command': 5})
    assert events == [('turn', 5), ('act', 5), ('turn', 6), ('act', 6)]
    assert inputs.timeouts == {'command': 1} and 'or the next percept first' in node.warnings[0]
    inputs.put('command', 5, 'c5')
    inputs.wait(percept(7), {'command': 6})
    assert events[-1] == ('turn', 7) and node.timer.running
    inputs.put('command', 6, 'c6')
    assert events[-1] == ('act', 7) and inputs.timeouts == {'command': 1}


def test_a_node_the_simulator_stopped_waiting_for_keeps_up_with_its_percepts():
    """A node the simulator waits for (as a skill or individual-strategy node; here with a captain's stream)
    whose input for percept 5 never comes: the simulator, whose own wait for its player is shorter, goes on
    without it. Percept 6 ends the wait of percept 5, and as the stream that ran out is not
    waited for again until its next message, the ones after act as they come, without the timer (a queue
    would keep them all behind percept 5's 4 s wait while the simulator runs ahead)."""
    node, inputs, events = player_inputs(newer_percept_ends_wait=True)
    inputs.put('command', 4, 'c4')
    for cycle in range(5, 105):
        inputs.wait(percept(cycle), {'command': cycle})
    assert [c for what, c in events if what == 'act'] == list(range(5, 105))
    assert not node.timer.running and not inputs.queued and inputs.waiting is None
    assert inputs.timeouts == {'command': 1} and len(node.warnings) == 1
    inputs.put('command', 105, 'c105')              # the stream is back: waited for again
    inputs.wait(percept(106), {'command': 106})
    assert events[-1] == ('turn', 106) and node.timer.running


def test_a_message_stamped_far_beyond_the_percepts_is_refused_and_counted():
    """A command stamped 10^12 (forged, or a broken node) would end every later wait at once and, eight of
    them, push every genuine command out of the stream: it is refused, counted, and the waits go on as before.
    Before the first percept nothing can be judged yet: such a message is dropped when that percept comes."""
    node, inputs, events = player_inputs(newer_percept_ends_wait=False)
    inputs.put('command', 10 ** 12, 'forged before any percept')
    inputs.put('command', 4, 'c4')
    inputs.wait(percept(5), {'command': 4})
    assert events == [('turn', 5), ('act', 5)]
    for k in range(8):
        inputs.put('command', 10 ** 12 + k, 'forged')
    inputs.put('command', 5 + inputs.AHEAD + 1, 'too far ahead')
    assert inputs.latest('command', 10 ** 13) == 'c4'
    inputs.wait(percept(6), {'command': 5})
    assert events[-1] == ('turn', 6) and node.timer.running        # waits for the genuine command of cycle 5
    inputs.put('command', 5, 'c5')
    assert events[-1] == ('act', 6) and inputs.timeouts == {'command': 0}
    inputs.put('command', 6 + inputs.AHEAD, 'within reach')
    assert inputs.latest('command', 10 ** 13) == 'within reach'
    assert inputs.rejections.counts == {'command:cycle_ahead': 10}
    assert len(node.warnings) == 1 and 'beyond the first percept' in node.warnings[0]


def test_an_input_timeout_that_is_not_a_positive_number_of_seconds_is_refused():
    for bad in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(ValueError, match='input_timeout must be a number of seconds > 0'):
            node_main.CycleInputs(FakeNode(), bad, lambda p: None)


RUNTIME_ERROR = '''
import sys
from rclpy.node import Node
from il_msgs_py import node_main

class Failing(Node):
    def __init__(self):
        super().__init__('failing')
        self.create_timer(0.05, self.tick)

    def tick(self):
        raise ValueError('a bug while running')

sys.exit(node_main.run(Failing, 'failing'))
'''


def test_an_error_while_the_node_runs_is_its_traceback_not_a_bad_parameter(ros_domain):
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros_domain))
    done = subprocess.run([sys.executable, '-c', RUNTIME_ERROR], capture_output=True, text=True, timeout=60, env=env)
    assert done.returncode == 1, done.stderr
    assert 'Traceback' in done.stderr and 'ValueError: a bug while running' in done.stderr
    assert 'bad parameter' not in done.stderr


def test_a_player_node_takes_its_mode_and_refuses_an_unknown_one(ros_domain):
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain)
    try:
        for mode, waits, timeout, ends in (('sync', False, 4.0, False), ('sync', True, 4.0, True),
                                           ('realtime', False, contract.REALTIME_INPUT_TIMEOUT_S, True),
                                           ('realtime', True, contract.REALTIME_INPUT_TIMEOUT_S, True)):
            node = rclpy.create_node('player', context=context, parameter_overrides=[
                rclpy.parameter.Parameter('mode', value=mode)])
            inputs = node_main.cycle_inputs(node, 4.0, lambda p: None, simulator_waits=waits)
            assert (inputs.timeout_s, inputs.newer_percept_ends_wait) == (timeout, ends), (mode, waits)
            node.destroy_node()
        node = rclpy.create_node('player', context=context, parameter_overrides=[
            rclpy.parameter.Parameter('mode', value='fast')])
        with pytest.raises(ValueError, match="mode must be one of sync, realtime, got 'fast'"):
            node_main.cycle_inputs(node, 4.0, lambda p: None, simulator_waits=True)
        node.destroy_node()
    finally:
        context.try_shutdown()
