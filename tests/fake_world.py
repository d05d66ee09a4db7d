"""A hand-made world model: the attributes skills and strategies read, set directly (team frame)."""
import math
from dataclasses import dataclass, field

from il_msgs_py.server_params import ServerParams


@dataclass
class Me:
    x: float = 0.0
    y: float = 0.0
    vx: float = 0.0
    vy: float = 0.0
    body: float = 0.0
    face: float = 0.0
    neck: float = 0.0
    stamina: float = 8000.0
    effort: float = 1.0
    conf: float = 1.0


@dataclass
class Thing:
    x: float
    y: float
    vx: float = 0.0
    vy: float = 0.0
    unum: int | None = None
    conf: float = 1.0
    last_seen: int = 0


@dataclass
class FakeWorld:
    side: str = 'left'
    unum: int = 5
    cycle: int = 100
    play_mode: str = 'play_on'
    me: Me = field(default_factory=Me)
    ball: Thing | None = None
    teammates: list = field(default_factory=list)
    opponents: list = field(default_factory=list)
    params: ServerParams = field(default_factory=ServerParams)
    heard: tuple = ()

    @property
    def opponent_goal(self):
        return (self.params.field.pitch_length / 2, 0.0)

    @property
    def own_goal(self):
        return (-self.params.field.pitch_length / 2, 0.0)

    @property
    def last_opponent(self):
        return self.opponents[0] if self.opponents else None

    def relative(self, x, y):
        d = math.hypot(x - self.me.x, y - self.me.y)
        a = math.degrees(math.atan2(y - self.me.y, x - self.me.x)) - self.me.body
        return d, (a + 180.0) % 360.0 - 180.0

    def ball_relative(self):
        return None if self.ball is None else self.relative(self.ball.x, self.ball.y)

    def kickable(self):
        return self.ball is not None and self.relative(self.ball.x, self.ball.y)[0] <= self.params.kickable_distance
