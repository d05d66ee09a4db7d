"""ROS-side rendering of the contract: /world_markers for RViz and /clock from cycles."""
import math

from geometry_msgs.msg import Point, Quaternion
from rosgraph_msgs.msg import Clock
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from .contract import MAX_PLAYERS, SIDES
from .field import FIELD, FieldGeometry
from .messages import WorldState

GOAL_DEPTH = 2.44  # rcssserver goal_depth
PLAYER_RADIUS = 0.3  # rcssserver player_size
BALL_DISPLAY_DIAMETER = 0.5  # the real 0.17 m ball vanishes when the whole pitch is in view
_WHITE = ColorRGBA(r=1.0, g=1.0, b=1.0, a=1.0)
_BALL = ColorRGBA(r=1.0, g=0.5, b=0.0, a=1.0)
_SIDE_COLOURS = {'left': ColorRGBA(r=1.0, g=0.85, b=0.0, a=1.0), 'right': ColorRGBA(r=0.1, g=0.4, b=1.0, a=1.0)}


def _time(cycle: int, cycle_period_s: float) -> tuple[int, int]:
    return divmod(round(cycle * cycle_period_s * 1e9), 10**9)


def clock_message(cycle: int, cycle_period_s: float = 0.1) -> Clock:
    """Simulated time at the start of cycle."""
    msg = Clock()
    msg.clock.sec, msg.clock.nanosec = _time(cycle, cycle_period_s)
    return msg


def _field_segments(g: FieldGeometry) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    hx, hy = g.pitch_length / 2, g.pitch_width / 2
    segments = list(g.lines().values()) + [((0.0, -hy), (0.0, hy))]
    for sx in (-1.0, 1.0):  # penalty and goal areas as three-sided boxes off each goal line
        for depth, half_width in ((g.penalty_area_length, g.penalty_area_width / 2),
                                  (g.goal_area_length, g.goal_area_width / 2)):
            x = sx * (hx - depth)
            segments += [((sx * hx, half_width), (x, half_width)), ((x, half_width), (x, -half_width)),
                         ((x, -half_width), (sx * hx, -half_width))]
    n = 48
    circle = [(g.center_circle_r * math.cos(2 * math.pi * i / n), g.center_circle_r * math.sin(2 * math.pi * i / n))
              for i in range(n + 1)]
    return segments + list(zip(circle, circle[1:]))


def world_markers(world: WorldState, frame_id: str = 'field', cycle_period_s: float = 0.1,
                  geometry: FieldGeometry = FIELD) -> MarkerArray:
    """Pitch, goals, ball and players (cylinder, number, body-direction arrow) of one WorldState."""
    sec, nanosec = _time(world.cycle, cycle_period_s)

    def marker(ns: str, mid: int, kind: int, x: float, y: float, z: float, sx: float, sy: float, sz: float,
               colour: ColorRGBA) -> Marker:
        m = Marker(ns=ns, id=mid, type=kind, action=Marker.ADD, color=colour)
        m.header.frame_id, m.header.stamp.sec, m.header.stamp.nanosec = frame_id, sec, nanosec
        m.pose.position.x, m.pose.position.y, m.pose.position.z = float(x), float(y), float(z)
        m.pose.orientation.w = 1.0
        m.scale.x, m.scale.y, m.scale.z = float(sx), float(sy), float(sz)
        return m

    # DELETEALL first so that players who left the world disappear from RViz
    markers = [Marker(ns='', id=0, action=Marker.DELETEALL)]
    lines = marker('field', 0, Marker.LINE_LIST, 0, 0, 0, 0.12, 0, 0, _WHITE)
    lines.points = [Point(x=float(x), y=float(y)) for seg in _field_segments(geometry) for x, y in seg]
    markers.append(lines)
    hx = geometry.pitch_length / 2
    for i, sx in enumerate((-1.0, 1.0)):
        markers.append(marker('goals', i, Marker.CUBE, sx * (hx + GOAL_DEPTH / 2), 0, 0.5,
                              GOAL_DEPTH, geometry.goal_width, 1.0, _WHITE))
    b = world.ball
    markers.append(marker('ball', 0, Marker.SPHERE, b.x, b.y, BALL_DISPLAY_DIAMETER / 2, BALL_DISPLAY_DIAMETER,
                          BALL_DISPLAY_DIAMETER, BALL_DISPLAY_DIAMETER, _BALL))
    for p in world.players:
        mid, colour = SIDES.index(p.side) * MAX_PLAYERS + p.unum, _SIDE_COLOURS[p.side]
        markers.append(marker('players', mid, Marker.CYLINDER, p.x, p.y, 0.5, 2 * PLAYER_RADIUS,
                              2 * PLAYER_RADIUS, 1.0, colour))
        label = marker('numbers', mid, Marker.TEXT_VIEW_FACING, p.x, p.y, 1.6, 0, 0, 1.0, _WHITE)
        label.text = str(p.unum)
        markers.append(label)
        arrow = marker('body', mid, Marker.ARROW, p.x, p.y, 1.05, 1.2, 0.15, 0.15, colour)
        yaw = math.radians(p.body)
        arrow.pose.orientation = Quaternion(z=math.sin(yaw / 2), w=math.cos(yaw / 2))
        markers.append(arrow)
    return MarkerArray(markers=markers)
