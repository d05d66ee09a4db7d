"""The captain node (`ros2 run il_team captain`, one per team): the team-strategy layer.

It rides along with one player of the team (the captain): from that player's own percepts it keeps a world
model (players out of view carried forward with decaying confidence), and every `decision_period` cycles it
discretises the game (il_team.captain) and chooses a formation. It broadcasts the formation on
/<side>/strategy every cycle (latched, so a player that starts late still gets it; every cycle, so that each
player knows it has the strategy of the cycle before and a sync-mode match is reproducible); the captain's
own player also announces each new decision by the simulator's `say`, so that players keep the last strategy
they heard. /<side>/captain/decision shows the state, the Q-values and the choice.

Implementations, by the `policy` parameter: `learned` (the Q-table at policy_path), `scripted` (by the
ball's third), `fixed:<formation>`, `random`.
"""
from __future__ import annotations

import random
import sys
from pathlib import Path

from rclpy.node import Node
from std_msgs.msg import String

from il_individual import formations
from il_msgs_py import contract, node_main
from il_msgs_py.messages import CaptainDecision, Command, TeamStrategy
from il_msgs_py.node_main import cycle_inputs
from il_msgs_py.qos import topic_qos
from il_msgs_py.rejections import Rejections
from il_skills import nets
from il_skills.world_model import WorldModel

from . import captain

WEIGHTS_DIR = Path(__file__).resolve().parent / 'weights'


def make_policy(policy: str, policy_path: Path | None, available: list[str], rng: random.Random):
    """The captain policy named by `policy` (learned, fixed:<formation>, random)."""
    if policy == 'learned':
        table = nets.QTable.load(policy_path or WEIGHTS_DIR / 'captain.npz', 'captain')
        return captain.LearnedCaptain(table, available)
    if policy.startswith('fixed:'):
        name = policy.split(':', 1)[1]
        if name not in available:
            raise ValueError(f'{policy}: no formation {name!r}; known: {sorted(available)}')
        return captain.FixedCaptain(name)
    if policy == 'scripted':
        return captain.ScriptedCaptain(available)
    if policy == 'random':
        return captain.RandomCaptain(available, rng)
    raise ValueError(f"policy must be 'learned', 'scripted', 'fixed:<formation>' or 'random', got {policy!r}")


class CaptainNode(Node):
    # errors of start-up that node_main.host says in one line, with exit code 1
    START_ERRORS = (nets.WeightsError, formations.FormationError)

    def __init__(self, **options):      # rclpy Node's keyword arguments (il_msgs_py.host gives its own to each)
        super().__init__('captain', **options)
        self.declare_parameter('side', 'left')
        self.declare_parameter('captain', 6)               # the captain's uniform number
        self.declare_parameter('policy', 'learned')
        self.declare_parameter('policy_path', '')          # '' = the shipped Q-table
        self.declare_parameter('decision_period', 100)     # cycles between decisions
        self.declare_parameter('formations_dir', '')       # '' = the built-in formations
        self.declare_parameter('seed', 0)
        g = lambda name: self.get_parameter(name).value  # noqa: E731
        self.side, self.unum = g('side'), int(g('captain'))
        if not 1 <= self.unum <= contract.MAX_PLAYERS:
            raise ValueError(f'captain must be a uniform number in 1..{contract.MAX_PLAYERS}, got {self.unum}')
        contract.player_namespace(self.side, self.unum)
        self.period = int(g('decision_period'))
        if self.period < 1:
            raise ValueError(f'decision_period must be >= 1, got {self.period}')
        self.formations = formations.load_dir(Path(g('formations_dir')) if g('formations_dir') else None)
        rng = random.Random(int(g('seed')) * 7 + (1 if self.side == 'right' else 0))
        path = Path(g('policy_path')) if g('policy_path') else None
        self.policy = make_policy(g('policy'), path, sorted(self.formations), rng)
        self.wm = WorldModel(self.side, self.unum)
        self.rejections = Rejections(self.get_logger().warning, inputs=('percept', 'command'))
        self.next_decision: int | None = None
        self.ball_at_decision: float | None = None
        self.formation: str | None = None
        self.decided = -1
        s, u = self.side, self.unum
        self.strategy_pub = self.create_publisher(String, contract.strategy_topic(s), topic_qos('strategy'))
        self.decision_pub = self.create_publisher(String, contract.captain_decision_topic(s),
                                                  topic_qos('captain_decision'))
        self.create_subscription(String, contract.percept_topic(s, u), self.on_percept, topic_qos('percept'))
        self.inputs = cycle_inputs(self, contract.SYNC_INPUT_TIMEOUT_S, self.on_ready,  # mode, input_timeout (s)
                                   simulator_waits=False)
        self.inputs.add('command', self.create_subscription(
            String, contract.command_topic(s, u), self.on_command, topic_qos('command')))
        self.get_logger().info(f'{s} captain {u}: {self.policy.name}, a decision every {self.period} cycles, '
                               f'formations {sorted(self.formations)}')

    def on_command(self, msg: String) -> None:
        command = self.rejections.decode(Command, msg, 'command')
        if command is not None:
            self.inputs.put('command', command.cycle, command)

    def on_percept(self, msg: String) -> None:
        percept = self.rejections.own_percept(msg, self.side, self.unum)
        if percept is not None:
            self.inputs.wait(percept, {'command': percept.cycle - 1})

    def on_ready(self, percept) -> None:
        self.wm.update(percept, self.inputs.latest('command', percept.cycle - 1))
        if self.next_decision is None or percept.cycle >= self.next_decision:
            self.decide(percept.cycle)
        self.strategy_pub.publish(TeamStrategy(cycle=percept.cycle, side=self.side, formation=self.formation,
                                               captain=self.unum, decided=self.decided).encode())

    def decide(self, cycle: int) -> None:
        parts = captain.observe(self.wm)
        state = captain.state_index(parts)
        choice = self.policy.choose(state)
        ball_x = self.wm.ball.x if self.wm.ball is not None else 0.0
        advance = 0.0 if self.ball_at_decision is None else ball_x - self.ball_at_decision
        self.ball_at_decision, self.next_decision = ball_x, cycle + self.period
        self.formation, self.decided = choice, cycle
        self.decision_pub.publish(CaptainDecision(
            cycle=cycle, side=self.side, captain=self.unum, policy=self.policy.name, state=state,
            state_parts=parts, q_values=self.policy.q_values(state), formation=choice,
            ball_advance=round(advance, 2)).encode())


def main(args=None):
    return node_main.run(CaptainNode, 'il_team', args=args)


if __name__ == '__main__':
    sys.exit(main())
