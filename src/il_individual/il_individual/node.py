"""The individual-strategy node (`ros2 run il_individual individual`, one per player).

Every cycle it decides which basic skill its player runs and asks its skill node for it on
/<side>/p<n>/skill, and says what it compared on /<side>/p<n>/decision. It keeps its own world model from the
player's percepts (not the skill node's summary: the choice needs every tracked player, which the summary
leaves out), replaying the commands the skill node sends (it listens to /<side>/p<n>/command too). The home
areas come from the team strategy: the captain's /<side>/strategy topic (latched, and sent every cycle), or
the captain's `say` heard in the percepts (so a player keeps the last strategy it heard when the topic is
silent), else the `formation` parameter. The captain's own player is the one that says it: its request
carries the announcement the first cycle it acts on a new decision.

Each cycle it acts once the command and the strategy of the cycle before are in (il_msgs_py.node_main.
CycleInputs), so that a sync-mode match is reproducible.

Implementations behind the same topics, picked by the `policy` parameter: `learned` (the dribble-or-pass net),
`scripted` (hand-written rules), `random` (a random choice at every branch).
"""
from __future__ import annotations

import random
import sys
import time
from pathlib import Path

from rclpy.node import Node
from std_msgs.msg import String

from il_msgs_py import contract, node_main
from il_msgs_py.node_main import STALE_S, SayOnce, cycle_inputs, wall_clock
from il_msgs_py.messages import Command, IndividualDecision, SkillRequest, TeamStrategy
from il_msgs_py.qos import topic_qos
from il_msgs_py.rejections import Rejections
from il_skills.nets import WeightsError
from il_skills.skills import registry
from il_skills.world_model import WorldModel

from . import formations
from .strategy import Individual, make_choice

# the captain sends the strategy every cycle: this many cycles without it (5 s in real time) is a captain that
# is gone, or that DDS does not link to this node
STRATEGY_STALE_CYCLES = 50


def say_message(formation: str) -> str:
    """What a captain's player says to announce a formation (the server's say carries at most 10 characters)."""
    return 'F' + formation[:formations.ANNOUNCED_CHARS]


def heard_formation(heard, side: str, names) -> str | None:
    """The formation a teammate announced in this cycle's hear messages, if any."""
    for h in heard:
        if h.sender == side and h.message.startswith('F'):
            prefix = h.message[1:]
            match = [n for n in names if n[:formations.ANNOUNCED_CHARS] == prefix]
            if len(match) == 1:
                return match[0]
    return None


class IndividualNode(Node):
    # errors of start-up that node_main.host says in one line, with exit code 1
    START_ERRORS = (WeightsError, formations.FormationError)

    def __init__(self, **options):      # rclpy Node's keyword arguments (il_msgs_py.host gives its own to each)
        super().__init__('individual', **options)
        self.declare_parameter('side', 'left')
        self.declare_parameter('unum', 1)
        self.declare_parameter('policy', 'learned')
        self.declare_parameter('formation', 'half_half')
        self.declare_parameter('formations_dir', '')    # '' = the built-in formations
        self.declare_parameter('weights_dir', '')       # '' = the shipped weights
        self.declare_parameter('seed', 0)
        g = lambda name: self.get_parameter(name).value  # noqa: E731
        self.side, self.unum = g('side'), int(g('unum'))
        contract.player_namespace(self.side, self.unum)
        self.policy = g('policy')
        self.formations = formations.load_dir(Path(g('formations_dir')) if g('formations_dir') else None)
        if g('formation') not in self.formations:
            raise ValueError(f'formation {g("formation")!r} is not one of {sorted(self.formations)}')
        self.formation = g('formation')
        weights = Path(g('weights_dir')) if g('weights_dir') else None
        rng = random.Random(int(g('seed')) * 100 + self.unum + (50 if self.side == 'right' else 0))
        skills = registry(weights)
        self.individual = Individual(make_choice(self.policy, weights, rng, skills['dribble']), skills, rng,
                                     randomize=self.policy == 'random')
        self.wm = WorldModel(self.side, self.unum)
        self.taken = None           # (captain, decided) of the last strategy taken from the topic
        self.first_cycle = None     # of the first percept acted on: since when a strategy is missing
        self.announced = -1         # `decided` cycle of the last strategy this player announced as captain
        self.last_percept_wall = None
        self.say_once = SayOnce(self.get_logger().warning)
        self.rejections = Rejections(self.get_logger().warning, inputs=('percept', 'strategy', 'command'))
        s, u = self.side, self.unum
        self.skill_pub = self.create_publisher(String, contract.skill_topic(s, u), topic_qos('skill'))
        self.decision_pub = self.create_publisher(String, contract.decision_topic(s, u), topic_qos('decision'))
        self.create_subscription(String, contract.percept_topic(s, u), self.on_percept, topic_qos('percept'))
        self.inputs = cycle_inputs(self, contract.SYNC_INPUT_TIMEOUT_S, self.decide,  # mode, input_timeout (s)
                                   simulator_waits=True)
        self.inputs.add('command', self.create_subscription(
            String, contract.command_topic(s, u), self.on_command, topic_qos('command')))
        self.inputs.add('strategy', self.create_subscription(
            String, contract.strategy_topic(s), self.on_strategy, topic_qos('strategy')))
        self.create_timer(STALE_S / 4, self.check_stale, clock=wall_clock())
        self.get_logger().info(f'{s} {u}: {self.policy} individual strategy, formation {self.formation}')

    def set_formation(self, name: str, source: str) -> None:
        if name not in self.formations:
            self.say_once(f'unknown-formation:{name}', f'{source} names an unknown formation {name!r}; '
                          f'keeping {self.formation}')
            return
        if name != self.formation:
            self.get_logger().info(f'formation {self.formation} -> {name} ({source})')
            self.formation = name

    def on_strategy(self, msg: String) -> None:
        strategy = self.rejections.decode(TeamStrategy, msg, 'strategy')
        if strategy is None:
            return
        if strategy.side != self.side:
            self.rejections.reject('strategy', 'other_side', f'a strategy for side {strategy.side!r}')
            return
        self.inputs.put('strategy', strategy.cycle, strategy)

    def on_command(self, msg: String) -> None:
        command = self.rejections.decode(Command, msg, 'command')
        if command is not None:
            self.inputs.put('command', command.cycle, command)

    def check_stale(self) -> None:
        if self.wm.play_mode == 'time_over':      # the match is over: no more percepts is what should happen
            return
        if self.last_percept_wall is not None and time.monotonic() - self.last_percept_wall > STALE_S:
            # no 'hold' request: sent on wall time, it could take the place of a request that the skill node has
            # not acted on yet; the skill node holds by itself once its latest request is REQUEST_STALE_CYCLES old
            self.say_once('stale', f'no percept for over {STALE_S} s: the world model is stale (the simulator '
                          f'gone, or waiting for a slow player); sending no requests')
        else:
            self.say_once.forget('stale')

    def check_strategy(self, cycle: int, strategy: TeamStrategy | None) -> None:
        """One line when the team strategy is missing or stale; the player keeps its formation meanwhile."""
        self.first_cycle = cycle if self.first_cycle is None else self.first_cycle
        since = strategy.cycle if strategy is not None else self.first_cycle
        if cycle - since <= STRATEGY_STALE_CYCLES:
            self.say_once.forget('strategy')
            return
        topic = contract.strategy_topic(self.side)
        if strategy is None:
            text = (f'no team strategy on {topic} in {cycle - since} cycles: playing formation {self.formation} '
                    f'(the formation parameter, or what the captain is heard to say)')
        else:
            text = (f'no team strategy on {topic} since cycle {since}: keeping formation {self.formation} '
                    f'(or what the captain is heard to say)')
        self.say_once('strategy', text)

    def on_percept(self, msg: String) -> None:
        percept = self.rejections.own_percept(msg, self.side, self.unum)
        if percept is None:
            return
        self.last_percept_wall = time.monotonic()
        self.inputs.wait(percept, {'command': percept.cycle - 1, 'strategy': percept.cycle - 1})

    def decide(self, percept) -> None:
        c = percept.cycle
        self.wm.update(percept, self.inputs.latest('command', c - 1))
        strategy = self.inputs.latest('strategy', c - 1)
        say = None
        if strategy is not None and (strategy.captain, strategy.decided) != self.taken:
            # a new decision (the topic repeats it every cycle; a formation heard since then stays)
            self.taken = (strategy.captain, strategy.decided)
            self.set_formation(strategy.formation, f'captain {strategy.captain}')
            if strategy.captain == self.unum and strategy.decided > self.announced:
                say, self.announced = say_message(strategy.formation), strategy.decided
        heard = heard_formation(percept.hear, self.side, self.formations)
        if heard is not None:
            self.set_formation(heard, 'heard from the captain')
        self.check_strategy(c, strategy)
        d = self.individual.decide(self.wm, self.formations[self.formation])
        self.skill_pub.publish(SkillRequest(cycle=c, skill=d.skill, args=d.args, say=say).encode())
        self.decision_pub.publish(IndividualDecision(
            cycle=c, side=self.side, unum=self.unum, strategy=d.strategy, formation=self.formation,
            skill=d.skill, args=d.args, scores=d.scores, reason=d.reason or '-').encode())


def main(args=None):
    return node_main.run(IndividualNode, 'il_individual', args=args)


if __name__ == '__main__':
    sys.exit(main())
