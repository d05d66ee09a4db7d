import dataclasses

import pytest

from il_msgs_py.field import FIELD, FLAG_NAMES, LINE_NAMES, FieldGeometry


def _swap(name: str, a: str, b: str) -> str:
    return ' '.join({a: b, b: a}.get(t, t) for t in name.split())


def test_there_are_55_flags_with_unique_positions():
    flags = FIELD.flags()
    assert len(flags) == 55 == len(FLAG_NAMES)
    assert len(set(flags.values())) == 55


def test_flags_are_mirror_symmetric():
    flags = FIELD.flags()
    for name, (x, y) in flags.items():
        assert flags[_swap(name, 'l', 'r')] == (-x + 0.0, y)
        assert flags[_swap(name, 't', 'b')] == (x, -y + 0.0)


@pytest.mark.parametrize('name, pos', [
    ('f c', (0, 0)), ('f c t', (0, 34)), ('f l t', (-52.5, 34)), ('g l', (-52.5, 0)), ('f g r b', (52.5, -7.01)),
    ('f p l c', (-36, 0)), ('f p r t', (36, 20.16)), ('f t l 50', (-50, 39)), ('f b 0', (0, -39)),
    ('f l t 30', (-57.5, 30)), ('f r 0', (57.5, 0)), ('f r b 10', (57.5, -10))])
def test_known_flag_positions(name, pos):
    assert FIELD.flags()[name] == pytest.approx(pos)


def test_lines():
    lines = FIELD.lines()
    assert set(lines) == set(LINE_NAMES) == {'l l', 'l r', 'l t', 'l b'}
    assert lines['l t'] == ((-52.5, 34), (52.5, 34))
    assert lines['l l'] == ((-52.5, -34), (-52.5, 34))


def test_geometry_is_frozen_and_parametric():
    with pytest.raises(dataclasses.FrozenInstanceError):
        FIELD.pitch_length = 1.0
    small = FieldGeometry(pitch_length=50.0, pitch_width=30.0)
    assert small.flags()['f r t'] == (25.0, 15.0)
    assert small.flags()['f t r 10'] == (10.0, 20.0)
