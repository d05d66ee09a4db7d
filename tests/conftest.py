"""Shared fixtures for tests that start ROS 2 processes.

DDS stays on loopback (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST) and every such test gets a ROS_DOMAIN_ID of
its own, so tests never see each other's nodes, nor anything else on the machine.
"""
import itertools
import os
import time
import warnings

import pytest
import shm

from il_msgs_py import contract

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
os.environ.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE', str(contract.FASTDDS_PROFILE))

# Each test takes the next of the domains whose ports stay out of the ephemeral range (contract.SAFE_DOMAINS),
# less the session's own (./run picks one in 1..100); parallel test sessions start at different points of the
# list, by PID.
_DOMAINS = [d for d in contract.SAFE_DOMAINS if str(d) != os.environ.get('ROS_DOMAIN_ID')]
_START = (os.getpid() % 8) * 14
_taken = itertools.count()
_SESSION_START = time.time()


@pytest.fixture(scope='session', autouse=True)
def working_directory_of_its_own(tmp_path_factory):
    """Run the session in a temporary folder: what a command writes by default (il match's runs/<time>/, a
    tournament's runs/tournament) lands there, not in the checkout."""
    before = os.getcwd()
    os.chdir(tmp_path_factory.mktemp('cwd'))
    yield
    os.chdir(before)


def pytest_terminal_summary(terminalreporter):
    """Remove the Fast DDS shared-memory files of this session's processes that died without closing them
    (the fault tests SIGKILL nodes): tests/shm.py."""
    removed = shm.remove_unused(since=_SESSION_START) if shm.SHM.is_dir() else []
    if removed:
        terminalreporter.write_line(f'removed {len(removed)} unused Fast DDS shared-memory segments and ports')


def played(returncode: int, out: str) -> dict:
    """The result of an `il match --json` that played its match to the end: exit code 0, or 1 where, after the
    result, il match's watchdog ended a hang in ROS's own teardown (rclpy / Fast DDS; README, "Teardown").
    That hang is upstream's and rare (once in some 140 matches): it is a warning here, so that the test
    session's summary shows each one, not a failure."""
    from il_cli.tournament import match_result
    result = match_result(out)
    assert result is not None, out[-3000:]
    if returncode != 0:
        after = out[out.rindex('"waits_ran_out"'):]
        assert returncode == 1 and 'Timeout (0:00:20)!' in after, out[-3000:]
        warnings.warn(f'il match played to the end, then its watchdog ended a hang in ROS teardown:\n{after[-1500:]}')
    return result


def fresh_domain() -> int:
    """The next domain of the list that no process of this host is on (a test run or `il tournament` beside
    this one takes domains of the same list)."""
    for n in _taken:
        if n >= len(_DOMAINS):
            raise RuntimeError(f'ran out of test domains ({len(_DOMAINS)})')
        domain = _DOMAINS[(_START + n) % len(_DOMAINS)]
        if not contract.domain_in_use(domain):
            return domain


class RosGraph:
    """A ROS 2 context in this test process on the test's own domain, plus the processes it starts."""

    def __init__(self, tmp_path):
        import rclpy
        from il_cli.processes import ProcessGroup
        self.domain = fresh_domain()
        self.env = dict(os.environ, ROS_DOMAIN_ID=str(self.domain))
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=self.domain)
        self.node = rclpy.create_node('test_probe', context=self.context)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.processes = ProcessGroup(log_dir=tmp_path / 'logs')

    def start(self, name, argv):
        return self.processes.start(name, argv, env=self.env)

    def start_players(self, side: str, n: int, **individual) -> list:
        """Players 1..n of a side: for each a skill node and an individual-strategy node with these
        parameters (besides side and unum). Returns the processes started."""
        from il_cli.processes import python_node
        from il_msgs_py import contract
        started = []
        for unum in range(1, n + 1):
            ns = contract.player_namespace(side, unum)
            base = {'side': side, 'unum': unum}
            started.append(self.start(f'{ns}/skills', python_node('il_skills.node', 'skills', ns, base)))
            started.append(self.start(f'{ns}/individual', python_node('il_individual.node', 'individual', ns,
                                                                      {**base, **individual})))
        return started

    def spin_until(self, condition, timeout=20.0, what='condition'):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if condition():
                return
            self.executor.spin_once(timeout_sec=0.05)
        logs = '\n'.join(f'--- {n.name}:\n' + ''.join(n.tail(15)) for n in self.processes.nodes)
        raise AssertionError(f'timed out after {timeout} s waiting for {what}\n{logs}')

    def answer(self, request, what, tries=4, wait=5.0):
        """The result of the service call that `request()` makes, sent again while unanswered: a service is
        "ready" once it has matched this client's requests, but Fast DDS drops the reply when the service has
        not also matched the client's reply reader within 100 ms (rmw_fastrtps#390, #467), which a loaded
        machine's discovery can take."""
        for _ in range(tries):
            future = request()
            resend_at = time.monotonic() + wait
            self.spin_until(lambda: future.done() or time.monotonic() > resend_at, timeout=wait + 1, what=what)
            if future.done():
                return future.result()
        raise AssertionError(f'no answer to {tries} requests, {wait} s apart, for {what}')

    def node_names(self):
        return {ns.rstrip('/') + '/' + n for n, ns in self.node.get_node_names_and_namespaces()}

    def close(self):
        self.processes.stop_all()
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


@pytest.fixture
def ros_domain() -> int:
    """A ROS_DOMAIN_ID of the test's own, for a test that starts its processes itself."""
    return fresh_domain()


@pytest.fixture
def ros_graph(tmp_path):
    graph = RosGraph(tmp_path)
    yield graph
    graph.close()


@pytest.fixture
def hosts():
    """Three hosts made of network namespaces (tests/netns.py), deleted afterwards."""
    from netns import Hosts, missing_tools
    why = missing_tools()
    if why is not None:
        pytest.skip(f'multi-host test: {why}')
    made = Hosts(prefix=f'il{os.getpid()}', net=os.getpid() % 250 + 1)
    try:
        made.up()
    except BaseException:
        made.down()
        raise
    yield made
    left_behind = made.down()
    assert not left_behind, f'processes left running in the namespaces: {left_behind}'
