"""The one translation of a Command into the core's action arrays: what it writes, what it names as clamped,
what it refuses."""
import math

import numpy as np
import pytest

from il_msgs_py.messages import Catch, Command, Dash, Kick, Move, Turn
from il_sim.core.commands import set_command
from il_sim.core.params import NoiseConfig, ServerParams
from il_sim.core.physics import DASH, NO_BODY, Actions
from il_sim.core.sim import Simulator
from il_sim.core.state import LEFT

P = ServerParams()
NAN, INF = math.nan, math.inf


@pytest.mark.parametrize('cmd, name', [
    (Command(cycle=0, body=Dash(NAN)), 'dash.power'),
    (Command(cycle=0, body=Dash(100.0, INF)), 'dash.direction'),
    (Command(cycle=0, body=Turn(-INF)), 'turn.moment'),
    (Command(cycle=0, body=Kick(NAN, 0.0)), 'kick.power'),
    (Command(cycle=0, body=Catch(NAN)), 'catch.direction'),
    (Command(cycle=0, body=Move(0.0, NAN)), 'move.y'),
    (Command(cycle=0, body=Dash(50.0), turn_neck=NAN), 'turn_neck.moment'),
])
def test_an_argument_that_is_not_finite_is_a_value_error_naming_it_and_nothing_is_written(cmd, name):
    a = Actions.idle(1, 1)
    with pytest.raises(ValueError, match=rf'^{name} must be finite, got (nan|-?inf)$'):
        set_command(a, 0, 0, cmd, P)
    assert a.kind[0, 0] == NO_BODY and np.isnan(a.turn_neck[0, 0]) and a.arg1[0, 0] == 0.0


def test_out_of_range_arguments_are_named_and_written_clamped_turn_neck_included():
    a = Actions.idle(1, 1)
    assert set_command(a, 0, 0, Command(cycle=0, body=Dash(150.0, -30.0), turn_neck=P.maxneckmoment + 1), P) == \
        ['dash.power', 'turn_neck.moment']
    assert (a.kind[0, 0], a.arg1[0, 0], a.arg2[0, 0], a.turn_neck[0, 0]) == \
        (DASH, P.max_dash_power, -30.0, P.maxneckmoment)
    assert set_command(a, 0, 0, Command(cycle=0, turn_neck=P.minneckmoment - 1), P) == ['turn_neck.moment']
    assert set_command(a, 0, 0, Command(cycle=0, turn_neck=P.minneckmoment), P) == []


def test_a_finite_value_beyond_float32_is_clamped_as_reported_not_refused():
    """1e39 is finite, out of range and beyond float32: written as it came it would be inf, and the step would
    refuse as not_finite the command the caller was told had been clamped."""
    sim = Simulator(batch=1, n_left=1, n_right=0, seed=0, noise=NoiseConfig.off())
    sim.set_play_mode('play_on')
    sim.place_player(LEFT, 1, 0.0, 0.0, body=0.0)
    a = Actions.idle(1, 1)
    assert set_command(a, 0, 0, Command(cycle=0, body=Dash(1e39), turn_neck=-1e39), P) == \
        ['dash.power', 'turn_neck.moment']
    assert (a.arg1[0, 0], a.turn_neck[0, 0]) == (P.max_dash_power, P.minneckmoment)
    report = sim.step(a)
    assert report.refused[0, 0] == 0 and sim.world.vel[0, 0, 0] > 0 and sim.world.neck[0, 0] == P.minneckang
