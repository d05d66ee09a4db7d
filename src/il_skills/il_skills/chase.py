"""A scripted kick-and-chase player: the simplest player that speaks the contract.

It needs no world model: it turns towards the ball it sees, runs at it, and kicks it towards the
opponents' goal when the goal is in view (else turns with the ball until it is). Before a kick-off it moves
to a spot in its own half. It is the sparring partner of the foundation and the reference for anyone
writing their own player node.
"""
from __future__ import annotations

import sys

from rclpy.node import Node
from std_msgs.msg import String

from il_msgs_py import auth, contract, node_main
from il_msgs_py.messages import Command, ContractError, Dash, Kick, Move, Percept, Turn
from il_msgs_py.qos import topic_qos

KICKABLE = 1.0          # a quantised ball distance at which the ball is surely within the kickable 1.085 m
MOVE_MODES = ('before_kick_off', 'goal_l', 'goal_r')


def kick_off_spot(unum: int) -> tuple[float, float]:
    """Where player unum waits for a kick-off, in its own team's frame (own half is x < 0)."""
    return (-1.0 - 4.0 * ((unum - 1) // 3), -8.0 + 8.0 * ((unum - 1) % 3))


def decide(percept: Percept) -> Command:
    """One command for this cycle from this cycle's percept alone."""
    their = 'r' if percept.side == 'left' else 'l'
    goal_name = 'g ' + their
    if percept.play_mode in MOVE_MODES:
        x, y = kick_off_spot(percept.unum)
        return Command(cycle=percept.cycle, body=Move(x, y))
    their_kick = percept.play_mode != 'play_on' and percept.play_mode.endswith('_' + their)
    see = percept.see
    if see is None:
        return Command(cycle=percept.cycle)        # no new visual this cycle: keep going, send nothing
    ball = see.ball
    if ball is None:
        return Command(cycle=percept.cycle, body=Turn(60.0))
    # directions in a percept are relative to the face; body commands are relative to the body
    ball_dir = ball.dir + percept.body.head_angle
    if ball.dist <= KICKABLE and not their_kick:
        goal = next((f for f in see.flags if f.name == goal_name), None)
        if goal is None:
            return Command(cycle=percept.cycle, body=Kick(15.0, 90.0))   # nudge it round while searching
        return Command(cycle=percept.cycle, body=Kick(100.0, goal.dir + percept.body.head_angle))
    if abs(ball_dir) > 10.0:
        return Command(cycle=percept.cycle, body=Turn(ball_dir))
    return Command(cycle=percept.cycle, body=Dash(100.0 if not their_kick else 0.0))


class ChasePlayer(Node):
    # errors of start-up that node_main.host says in one line, with exit code 1
    START_ERRORS = (auth.KeyFileError,)

    def __init__(self, **options):      # rclpy Node's keyword arguments (il_msgs_py.host gives its own to each)
        super().__init__('chase', **options)
        self.declare_parameter('side', 'left')
        self.declare_parameter('unum', 1)
        self.declare_parameter('key_file', '')          # this player's command key (il_msgs_py.auth); '' = unsigned
        self.side = self.get_parameter('side').value
        self.unum = int(self.get_parameter('unum').value)
        key_file = self.get_parameter('key_file').value
        self.key = auth.load_key(key_file) if key_file else None
        self.command_pub = self.create_publisher(
            String, contract.command_topic(self.side, self.unum), topic_qos('command'))
        self.create_subscription(String, contract.percept_topic(self.side, self.unum), self.on_percept,
                                 topic_qos('percept'))
        self.bad_percepts = 0

    def on_percept(self, msg: String) -> None:
        try:
            percept = Percept.decode(msg)
        except ContractError as e:
            self.bad_percepts += 1
            if self.bad_percepts == 1:
                self.get_logger().warning(f'ignoring a malformed percept ({e}); further ones are counted')
            return
        command = decide(percept)
        if self.key is not None:
            command = auth.sign(self.key, self.side, self.unum, command)
        self.command_pub.publish(command.encode())


def main(args=None):
    return node_main.run(ChasePlayer, 'il_skills chase', args=args)


if __name__ == '__main__':
    sys.exit(main())
