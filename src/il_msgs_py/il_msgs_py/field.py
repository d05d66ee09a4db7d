"""Field geometry and the rcssserver's named field markers.

Frame: metres, origin at the centre spot, the left team attacks +x, y up ("t"/top is +y).
Pure python: the simulator core imports this without ROS.
"""
from dataclasses import dataclass

Point = tuple[float, float]


@dataclass(frozen=True)
class FieldGeometry:
    pitch_length: float = 105.0
    pitch_width: float = 68.0
    pitch_margin: float = 5.0  # the numbered flags stand this far outside the lines
    goal_width: float = 14.02
    penalty_area_length: float = 16.5
    penalty_area_width: float = 40.32
    center_circle_r: float = 9.15
    goal_area_length: float = 5.5
    goal_area_width: float = 18.32

    def flags(self) -> dict[str, Point]:
        """The server's 55 flags and goals, by their server names."""
        hx, hy, m = self.pitch_length / 2, self.pitch_width / 2, self.pitch_margin
        px, py, gy = hx - self.penalty_area_length, self.penalty_area_width / 2, self.goal_width / 2
        f = {'f c': (0.0, 0.0), 'f c t': (0.0, hy), 'f c b': (0.0, -hy)}
        for s, sx in (('l', -1.0), ('r', 1.0)):
            f |= {f'f {s} t': (sx * hx, hy), f'f {s} b': (sx * hx, -hy),
                  f'f p {s} t': (sx * px, py), f'f p {s} c': (sx * px, 0.0), f'f p {s} b': (sx * px, -py),
                  f'g {s}': (sx * hx, 0.0), f'f g {s} t': (sx * hx, gy), f'f g {s} b': (sx * hx, -gy)}
        for s, sy in (('t', 1.0), ('b', -1.0)):  # along the touch lines, every 10 m
            f[f'f {s} 0'] = (0.0, sy * (hy + m))
            f |= {f'f {s} {h} {d}': (sx * d, sy * (hy + m))
                  for h, sx in (('l', -1.0), ('r', 1.0)) for d in (10, 20, 30, 40, 50)}
        for s, sx in (('l', -1.0), ('r', 1.0)):  # behind the goal lines, every 10 m
            f[f'f {s} 0'] = (sx * (hx + m), 0.0)
            f |= {f'f {s} {v} {d}': (sx * (hx + m), sy * d)
                  for v, sy in (('t', 1.0), ('b', -1.0)) for d in (10, 20, 30)}
        return f

    def lines(self) -> dict[str, tuple[Point, Point]]:
        """The four boundary lines the server reports, by their server names."""
        hx, hy = self.pitch_length / 2, self.pitch_width / 2
        return {'l l': ((-hx, -hy), (-hx, hy)), 'l r': ((hx, -hy), (hx, hy)),
                'l t': ((-hx, hy), (hx, hy)), 'l b': ((-hx, -hy), (hx, -hy))}


FIELD = FieldGeometry()
FLAG_NAMES = frozenset(FIELD.flags())
LINE_NAMES = frozenset(FIELD.lines())
