"""The skill node (`ros2 run il_skills skills`, one per player): percepts in, one body command per cycle out.

It keeps the player's world model from its own percepts, runs the skill the individual-strategy layer asks
for on /<side>/p<n>/skill (with its arguments, and anything to say), and publishes the command to the
simulator, plus what it believes on /<side>/p<n>/world_model. While an individual-strategy node drives it, it
acts on a cycle once that cycle's request is in (or after `input_timeout`), so that it acts on this cycle's
decision and a sync-mode match is reproducible. Without a valid request, or with none newer than
REQUEST_STALE_CYCLES (its individual-strategy node gone, or deaf to the simulator), it holds its position facing
the ball and says why, once. Only numpy at run time: the learned skills are exported weights, never torch.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

from rclpy.node import Node
from std_msgs.msg import String

from il_msgs_py import auth, contract, node_main
from il_msgs_py.node_main import STALE_S, SayOnce, cycle_inputs, wall_clock
from il_msgs_py.messages import Command, SkillRequest, WorldModelSummary
from il_msgs_py.qos import topic_qos
from il_msgs_py.rejections import Rejections

from .nets import WeightsError
from .skills import registry
from .skills.base import SkillError, hold
from .world_model import WorldModel

# an individual-strategy node sends a request every cycle: one this many cycles old is not its decision any more
REQUEST_STALE_CYCLES = 10


class SkillNode(Node):
    # errors of start-up that node_main.host says in one line, with exit code 1
    START_ERRORS = (WeightsError, auth.KeyFileError)

    def __init__(self, **options):      # rclpy Node's keyword arguments (il_msgs_py.host gives its own to each)
        super().__init__('skills', **options)
        self.declare_parameter('side', 'left')
        self.declare_parameter('unum', 1)
        self.declare_parameter('weights_dir', '')       # '' = the shipped weights
        self.declare_parameter('key_file', '')          # this player's command key (il_msgs_py.auth); '' = unsigned
        self.side = self.get_parameter('side').value
        self.unum = int(self.get_parameter('unum').value)
        contract.player_namespace(self.side, self.unum)  # validates both, with a clear error
        weights = self.get_parameter('weights_dir').value
        key_file = self.get_parameter('key_file').value
        self.key = auth.load_key(key_file) if key_file else None
        self.skills = registry(Path(weights) if weights else None)
        self.wm = WorldModel(self.side, self.unum)
        self.request: SkillRequest | None = None    # the request the last command served
        self.last_command: Command | None = None
        self.said = -1                              # cycle of the last request whose `say` was sent
        self.say_once = SayOnce(self.get_logger().warning)
        self.rejections = Rejections(self.get_logger().warning, inputs=('percept', 'skill'))
        s, u = self.side, self.unum
        self.command_pub = self.create_publisher(String, contract.command_topic(s, u), topic_qos('command'))
        self.summary_pub = self.create_publisher(String, contract.world_model_topic(s, u), topic_qos('world_model'))
        self.create_subscription(String, contract.percept_topic(s, u), self.on_percept, topic_qos('percept'))
        # mode, input_timeout: the longest wait for a request (wall s)
        self.inputs = cycle_inputs(self, contract.SYNC_REQUEST_TIMEOUT_S, self.act, simulator_waits=True,
                                   on_turn=self.update)
        self.inputs.add('request', self.create_subscription(
            String, contract.skill_topic(s, u), self.on_skill, topic_qos('skill')))
        self.last_percept_wall: float | None = None
        self.create_timer(STALE_S / 4, self.check_stale, clock=wall_clock())
        self.get_logger().info(f'{s} {u}: skills {sorted(self.skills)}')

    def check_stale(self) -> None:
        """No percept for STALE_S (wall time, as sim time stops with the simulator): say so once and send
        nothing, so the player stands still; speak again once percepts are back and stop again."""
        if self.wm.play_mode == 'time_over':      # the match is over: no more percepts is what should happen
            return
        if self.last_percept_wall is not None and time.monotonic() - self.last_percept_wall > STALE_S:
            self.say_once('stale', f'no percept for over {STALE_S} s: is the simulator gone (or waiting for a '
                          f'slow player)? holding still')
        else:
            self.say_once.forget('stale')

    def on_skill(self, msg: String) -> None:
        request = self.rejections.decode(SkillRequest, msg, 'skill')
        if request is None:
            return
        if request.skill not in self.skills:
            self.rejections.reject('skill', 'unknown_skill', f'unknown skill {request.skill!r}, known: '
                                   f'{sorted(self.skills)}; keeping the last request')
            return
        self.inputs.put('request', request.cycle, request)

    def on_percept(self, msg: String) -> None:
        percept = self.rejections.own_percept(msg, self.side, self.unum)
        if percept is None:
            return
        self.last_percept_wall = time.monotonic()
        self.inputs.wait(percept, {'request': percept.cycle})

    def update(self, percept) -> None:
        """The world model brought up to the percept as its turn comes: while the individual-strategy node
        decides (it needs only this node's own last command), so that only the skill itself waits for the
        request."""
        self.wm.update(percept, self.last_command)

    def act(self, percept) -> None:
        """Run the latest request (this cycle's, once in) on the world model of this cycle and send the
        command, with the request's `say` the first time it is served."""
        self.request = self.inputs.latest('request', percept.cycle) or self.request
        command, skill = self.decide()
        say = self.request.say if self.request is not None and self.request.cycle > self.said else None
        if say is not None:
            command = Command(cycle=command.cycle, body=command.body, turn_neck=command.turn_neck,
                              change_view=command.change_view, say=say)
            self.said = self.request.cycle
        self.last_command = command
        if self.key is not None:
            command = auth.sign(self.key, self.side, self.unum, command)
        self.command_pub.publish(command.encode())
        self.summary_pub.publish(self.summary(skill, command).encode())

    def decide(self) -> tuple[Command, str]:
        """This cycle's command and the name of the skill that made it (hold when none can)."""
        if self.request is None:
            self.say_once('no-request', 'no skill request yet: holding position, facing the ball')
            return hold(self.wm), 'hold'
        if self.wm.cycle - self.request.cycle > REQUEST_STALE_CYCLES:
            self.say_once('stale-request', f'no skill request since cycle {self.request.cycle} (over '
                          f'{REQUEST_STALE_CYCLES} cycles): holding position, facing the ball')
            return hold(self.wm), 'hold'
        self.say_once.forget('stale-request')
        name = self.request.skill
        try:
            return self.skills[name].act(self.wm, self.request.args), name
        except SkillError as e:
            # by the skill and the kind of refusal, not the message: it holds the values a request sent, which
            # may differ every cycle; counted for each cycle the request was not served
            self.rejections.reject('skill', f'{name}:{e.reason}', f'cannot serve {name} {self.request.args}: {e}; '
                                   f'holding')
            return hold(self.wm), 'hold'

    def summary(self, skill: str, command: Command) -> WorldModelSummary:
        wm, me, ball = self.wm, self.wm.me, self.wm.ball
        return WorldModelSummary(
            cycle=wm.cycle, side=self.side, unum=self.unum, skill=skill,
            command=type(command.body).__name__.lower() if command.body is not None else 'none',
            x=me.x, y=me.y, body=me.body, self_conf=me.conf,
            ball_x=ball.x if ball else None, ball_y=ball.y if ball else None, ball_conf=ball.conf if ball else 0.0,
            teammates=len(wm.teammates), opponents=len(wm.opponents))


def main(args=None):
    return node_main.run(SkillNode, 'il_skills', args=args)


if __name__ == '__main__':
    sys.exit(main())
