import json
import math

import pytest
from hypothesis import given
from hypothesis import strategies as st
from msgs_strategies import FAST, MESSAGE_STRATEGIES, any_message, json_values, percepts
from std_msgs.msg import String

from il_msgs_py import messages as m
from il_msgs_py.contract import MAX_MESSAGE_CHARS, SCHEMA_VERSION

MESSAGE_CLASSES = list(MESSAGE_STRATEGIES)


def test_every_message_of_the_contract_has_a_strategy():
    assert set(MESSAGE_CLASSES) == set(m.MESSAGES.values())


def _percept_dict() -> dict:
    player = dict(dist=12.2, dir=-30, side='right', unum=4, distchg=None, dirchg=None, body_dir=None,
                  head_dir=None, in_cone=True)
    return dict(v=SCHEMA_VERSION, type='Percept', cycle=7, side='left', unum=3, play_mode='play_on',
                body=dict(stamina=7945, effort=1, recovery=1, capacity=130555, speed=0.24, speed_dir=-1,
                          head_angle=0, view_width='normal', counts={k: 0 for k in m.COUNT_KEYS}),
                see=dict(ball=None, players=[player, dict(player, unum=5)], flags=[dict(name='f c', dist=3, dir=0)],
                         lines=[]),
                hear=[dict(sender='referee', unum=None, dir=None, message='play_on')])


def _decode_error(cls, payload) -> m.ContractError:
    text = payload if isinstance(payload, str) else json.dumps(payload)
    with pytest.raises(m.ContractError) as info:
        cls.decode(text)
    return info.value


@FAST
@given(any_message)
def test_round_trip(msg):
    encoded = msg.encode()
    assert isinstance(encoded, String)
    assert type(msg).decode(encoded) == msg
    assert type(msg).decode(encoded.data) == msg
    assert type(msg).from_dict(json.loads(json.dumps(msg.to_dict()))) == msg


@FAST
@given(st.one_of(st.builds(m.Dash, st.floats(-1e3, 1e3)), st.builds(m.Kick, st.floats(), st.floats()),
                 st.builds(m.SeenBall, st.floats(0, 1), st.floats(), st.none(), st.none(), st.booleans())))
def test_nested_parts_round_trip_or_refuse_non_finite_or_huge(part):
    text = json.dumps({'v': 1, 'type': type(part).__name__, **part.to_dict()})
    try:
        assert type(part).decode(text) == part
    except m.ContractError as e:
        value = getattr(part, e.field)
        assert (e.reason == 'not finite' and not math.isfinite(value)) or \
            (e.reason.startswith('beyond') and abs(value) > m.NUMBER_MAX)


def test_encoding_is_compact_and_versioned():
    data = m.Command(5, m.Dash(80.0)).encode().data
    assert data.startswith('{"v":1,"type":"Command","cycle":5,"body":{"kind":"dash","power":80.0,')
    assert ' ' not in data


def test_integers_are_accepted_as_floats_and_defaults_fill_in():
    cmd = m.Command.decode('{"v":1,"type":"Command","cycle":2,"body":{"kind":"dash","power":50}}')
    assert cmd == m.Command(2, m.Dash(50.0, 0.0))
    assert type(cmd.body.power) is float
    percept = m.Percept.decode(json.dumps(_percept_dict()))
    assert percept.see.players[1].unum == 5 and percept.body.stamina == 7945.0


def test_a_game_state_without_a_match_id_decodes_with_an_empty_one():
    # what a simulator started by hand publishes, and one that predates the field: match ''
    game = m.GameState.decode('{"v":1,"type":"GameState","cycle":1,"play_mode":"play_on","score_left":0,'
                              '"score_right":0,"half":1,"team_size_left":1,"team_size_right":1}')
    assert game.match == '' and m.GameState.decode(game.encode()) == game


def test_out_of_range_commands_are_left_to_the_simulator():
    cmd = m.Command.decode('{"v":1,"type":"Command","cycle":0,"body":{"kind":"kick","power":1e6,"direction":-900}}')
    assert cmd.body == m.Kick(1e6, -900.0)


@pytest.mark.parametrize('mutate, field', [
    (lambda d: d.update(v=2), 'v'),
    (lambda d: d.update(v=True), 'v'),
    (lambda d: d.update(v=1.0), 'v'),
    (lambda d: d.pop('v'), 'v'),
    (lambda d: d.update(type='Command'), 'type'),
    (lambda d: d.pop('cycle'), 'cycle'),
    (lambda d: d.update(extra=1), 'extra'),
    (lambda d: d['see']['players'][1].pop('dist'), 'see.players[1].dist'),
    (lambda d: d['see']['players'][1].update(dist=float('nan')), 'see.players[1].dist'),
    (lambda d: d['see']['players'][1].update(dist=-1.0), 'see.players[1].dist'),
    (lambda d: d['see']['players'][0].update(unum=12), 'see.players[0].unum'),
    (lambda d: d['body'].update(stamina=float('inf')), 'body.stamina'),
    (lambda d: d['body'].update(stamina=True), 'body.stamina'),
    (lambda d: d['body'].update(stamina='7945'), 'body.stamina'),
    (lambda d: d['body']['counts'].pop('say'), 'body.counts.say'),
    (lambda d: d['body']['counts'].update(say=1.0), 'body.counts.say'),
    (lambda d: d['body'].update(view_width='huge'), 'body.view_width'),
    (lambda d: d.update(unum=True), 'unum'),
    (lambda d: d.update(side='centre'), 'side'),
    (lambda d: d.update(play_mode='penalty'), 'play_mode'),
    (lambda d: d['see']['flags'].append(dict(name='l l', dist=1, dir=0)), 'see.flags[1].name'),
    (lambda d: d['see'].update(lines=[dict(name='f c', dist=1, dir=0)]), 'see.lines[0].name'),
    (lambda d: d['hear'][0].update(sender='coach'), 'hear[0].sender'),
    (lambda d: d.update(hear={}), 'hear'),
    (lambda d: d.update(see=[]), 'see'),
])
def test_decode_names_the_offending_field(mutate, field):
    d = _percept_dict()
    mutate(d)
    assert _decode_error(m.Percept, d).field == field


@pytest.mark.parametrize('text, field', [
    ('{"v":1,"type":"Command","cycle":1,"body":{"kind":"dash","power":true}}', 'body.power'),
    ('{"v":1,"type":"Command","cycle":1,"body":{"kind":"dash","power":NaN}}', 'body.power'),
    ('{"v":1,"type":"Command","cycle":1,"body":{"kind":"dash","power":1e400}}', 'body.power'),
    ('{"v":1,"type":"Command","cycle":1,"body":{"kind":"dash","power":1' + '0' * 400 + '}}', 'body.power'),
    ('{"v":1,"type":"Command","cycle":1,"body":{"kind":"fly","power":1}}', 'body.kind'),
    ('{"v":1,"type":"Command","cycle":1,"body":{"power":1}}', 'body.kind'),
    ('{"v":1,"type":"Command","cycle":1,"body":{"kind":"turn","power":1}}', 'body.power'),
    ('{"v":1,"type":"Command","cycle":1.0}', 'cycle'),
    ('{"v":1,"type":"Command","cycle":-1}', 'cycle'),
    ('{"v":1,"type":"Command","cycle":1,"say":"hello world"}', 'say'),
    ('{"v":1,"type":"Command","cycle":1,"say":"(hi)"}', 'say'),
    ('{"v":1,"type":"Command","cycle":1,"say":""}', 'say'),
    ('{"v":1,"type":"Command","cycle":1,"tag":"XYZ"}', 'tag'),
    ('{"v":1,"type":"Command","cycle":1,"change_view":"high"}', 'change_view'),
    ('{"v":1,"type":"Command","cycle":1', 'data'),
    ('[1,2]', 'data'),
    ('[' * 100000, 'data'),
    ('"x' + 'y' * MAX_MESSAGE_CHARS + '"', 'data'),
    ('{"v":1,"type":"SkillRequest","cycle":1,"skill":"go","args":{"x":false}}', 'args.x'),
    ('{"v":1,"type":"SimStats","cycles":1,"commands_received":0,"commands_applied":0,"late":0,'
     '"rejected":{"bad":-1},"waited_timeouts":0}', 'rejected.bad'),
    ('{"v":1,"type":"GameState","cycle":1,"play_mode":"play_on","score_left":0,"score_right":0,"half":1,'
     '"team_size_left":1,"team_size_right":1,"match":"a b"}', 'match'),
])
def test_decode_rejects(text, field):
    cls = m.MESSAGES[json.loads(text)['type']] if text.startswith('{"v":1,"type":"') and text.endswith('}') \
        else m.Command
    error = _decode_error(cls, text)
    assert error.field == field
    assert str(error).startswith(field + ': ')
    if field == 'data' and len(text) > MAX_MESSAGE_CHARS:
        assert error.reason.startswith('too large')


@pytest.mark.parametrize('text, key', [
    ('{"v":1,"type":"Command","cycle":1,"cycle":2}', 'cycle'),
    ('{"v":1,"type":"Command","cycle":1,"body":{"kind":"dash","power":100,"power":0}}', 'power'),
    ('{"v":1,"v":1,"type":"Command","cycle":1}', 'v'),
    ('{"v":1,"type":"Command","cycle":1,"\\u00e9":1,"\\u00e9":2}', '\\xe9'),
])
def test_a_key_named_twice_is_refused_not_read_as_either(text, key):
    error = _decode_error(m.Command, text)
    assert (error.field, error.reason) == ('data', f'invalid JSON: duplicate key {key}')


def test_numbers_beyond_what_a_receiver_can_compute_with_are_refused():
    """1e300 is finite, but a receiver squaring it (a speed, a distance) gets inf and then NaN: every number is
    bounded by NUMBER_MAX and every integer (a cycle) by INT_MAX."""
    d = _percept_dict()
    d['body']['speed'] = 1e300
    assert _decode_error(m.Percept, d).field == 'body.speed'
    d = _percept_dict()
    d['see']['players'][0]['dist'] = m.NUMBER_MAX * 1.01
    assert _decode_error(m.Percept, d).field == 'see.players[0].dist'
    d = _percept_dict()
    d['cycle'] = m.INT_MAX + 1
    assert _decode_error(m.Percept, d).field == 'cycle'
    d['cycle'], d['body']['speed'] = m.INT_MAX, m.NUMBER_MAX
    assert m.Percept.decode(json.dumps(d)).body.speed == m.NUMBER_MAX
    assert _decode_error(m.SkillRequest, {'v': 1, 'type': 'SkillRequest', 'cycle': 1, 'skill': 'pass',
                                          'args': {'target': 10 ** 30}}).field == 'args.target'


def test_an_unknown_key_is_named_in_printable_ascii():
    """Receivers count refusals by the error's field and publish the counts (SimStats.rejected, whose keys must
    be printable ASCII): a key of any characters is named escaped, and cut short."""
    error = _decode_error(m.Command, '{"v":1,"type":"Command","cycle":1,"body":{"kind":"dash","power":1,'
                                     '"\u00e9\\n\u2603":1}}')
    assert error.field.startswith('body.') and error.reason == 'unknown key'
    assert all(' ' <= c <= '~' for c in error.field)
    stats = m.SimStats(1, 0, 0, 0, {'malformed:' + error.field: 1}, 0)
    assert m.SimStats.decode(stats.encode()) == stats
    assert len(_decode_error(m.Command, {'v': 1, 'type': 'Command', 'cycle': 1, 'x' * 500: 1}).field) == 40


def test_schema_version_message():
    assert _decode_error(m.GameState, '{"v":2,"type":"GameState"}').reason == 'schema version 2, expected 1'


# ---- nothing but ContractError, whatever arrives ----

def _decode_or_contract_error(cls, payload):
    try:
        decoded = cls.decode(payload) if isinstance(payload, str) else cls.from_dict(payload)
    except m.ContractError as e:
        return e
    decoded.to_json()  # what decodes is valid: it encodes again without NaN
    return decoded


@FAST
@given(st.sampled_from(MESSAGE_CLASSES), st.text(max_size=200))
def test_arbitrary_text(cls, text):
    _decode_or_contract_error(cls, text)


@FAST
@given(st.sampled_from(MESSAGE_CLASSES), json_values)
def test_arbitrary_json_values(cls, value):
    _decode_or_contract_error(cls, value)
    _decode_or_contract_error(cls, json.dumps(value))
    if isinstance(value, dict):
        _decode_or_contract_error(cls, json.dumps({'v': 1, 'type': cls.__name__, **value}))


def _paths(value, path=''):
    """(path as ContractError names it, container, key) for every dict key and list item inside value."""
    items = value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, list) else ()
    for k, v in items:
        sub = f'{path}[{k}]' if isinstance(value, list) else f'{path}.{k}' if path else k
        yield sub, value, k
        yield from _paths(v, sub)


@FAST
@given(any_message | percepts, st.data())
def test_mutated_messages(msg, data):
    d = msg.to_dict()
    paths = list(_paths(d))
    path, container, key = data.draw(st.sampled_from(paths))
    if data.draw(st.booleans()):
        del container[key]
        result = _decode_or_contract_error(type(msg), d)
        if isinstance(result, m.ContractError) and isinstance(container, dict):
            assert result.field == path
    else:
        container[key] = data.draw(json_values)
        _decode_or_contract_error(type(msg), d)
    _decode_or_contract_error(type(msg), json.dumps({'v': 1, 'type': type(msg).__name__, **d}))



def _outcome(read, d):
    try:
        return read(d, 'see.players[0]')
    except m.ContractError as e:
        return ('refused', e.field, e.reason)


TRICKY = [None, True, False, 0, 1, 11, 12, -1, 0.0, -0.0, 1.5, -1.5, m.NUMBER_MAX, -m.NUMBER_MAX, 1e10, -1e10,
          math.inf, -math.inf, math.nan, 'left', 'right', 'us', '', 'f c', 'l l', 'F', [], {}, [1.0], {'x': 1}]


@pytest.mark.parametrize('part', [
    m.SeenPlayer(12.5, -30.0, 'right', 7, 0.1, -2.0, 45.0, 50.0, True),
    m.SeenPlayer(40.0, 10.0, None, None, None, None, None, None, False),
    m.SeenMarker('f c', 8.2, 0.0), m.SeenMarker('l b', 30.0, -88.0)])
def test_the_quick_reading_of_seen_players_and_markers_takes_and_refuses_what_the_long_way_does(part):
    """SeenPlayer and SeenMarker (most of a percept) take a simulator's dict in one test and leave anything
    else to `read`, which checks each field: both give the same object (the same types), or the same error,
    for every field set to every kind of value, left out, or joined by a key of no field."""
    cls = type(part)
    base = part.to_dict()
    cases = [base, {**base, 'extra': 1.0}, {**base, 'Dist': base['dist']}]
    cases += [{k: v for k, v in base.items() if k != key} for key in base]
    cases += [{**base, key: value} for key in base for value in TRICKY]
    for d in cases:
        quick, long_way = _outcome(cls.from_dict, d), _outcome(cls.read, d)
        assert quick == long_way, d
        if not isinstance(quick, tuple):
            assert [type(getattr(quick, k)) for k in base] == [type(getattr(long_way, k)) for k in base], d
    assert cls.from_dict(base) == part
