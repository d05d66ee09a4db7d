"""Physics against numbers derived by hand from the spec's equations, with every noise source off."""
import numpy as np
import pytest

from il_sim.core.params import NoiseConfig, ServerParams
from il_sim.core.physics import CATCH, DASH, KICK, MOVE, NOT_FINITE, REFUSED_REASONS, TURN, Actions
from il_sim.core.sim import Simulator
from il_sim.core.state import LEFT, RIGHT, WIDE

P = ServerParams()


def quiet_sim(n_left=1, n_right=0, batch=1):
    sim = Simulator(batch=batch, n_left=n_left, n_right=n_right, noise=NoiseConfig.off(), seed=0)
    sim.set_play_mode('play_on')
    sim.place_ball(30.0, 30.0)                            # out of the way unless a test places it
    return sim


def act(sim, p, kind, a1=0.0, a2=0.0):
    a = Actions.idle(sim.world.batch, sim.world.n_players)
    a.kind[:, p], a.arg1[:, p], a.arg2[:, p] = kind, a1, a2
    return a


def test_ten_dashes_from_rest_follow_the_recurrence():
    sim = quiet_sim()
    sim.place_player(LEFT, 1, 0.0, 0.0, body=0.0)
    accel = 1.0 * 100 * 1.0 * P.dash_power_rate          # effort * power * dir_rate * dash_power_rate = 0.6
    v, x = 0.0, 0.0
    for _ in range(10):
        sim.step(act(sim, 0, DASH, 100.0, 0.0))
        v = min(v + accel, P.player_speed_max)
        x += v
        v *= P.player_decay                               # 0.24, 0.336, 0.3744, ... -> 0.4
        assert sim.world.vel[0, 0, 0] == pytest.approx(v, abs=1e-5)
        assert sim.world.vel[0, 0, 1] == pytest.approx(0.0, abs=1e-6)
        assert sim.world.pos[0, 0, 0] == pytest.approx(x, abs=1e-4)
    assert v == pytest.approx(0.4 * (1 - 0.4 ** 10), abs=1e-6)


def test_side_and_back_dash_rates():
    sim = quiet_sim()
    sim.place_player(LEFT, 1, 0.0, 0.0, body=0.0)
    sim.step(act(sim, 0, DASH, 100.0, 90.0))              # dir_rate 0.4, to the left (+y)
    assert sim.world.vel[0, 0, 1] == pytest.approx(100 * 0.4 * 0.006 * 0.4, abs=1e-5)
    sim.place_player(LEFT, 1, 0.0, 0.0, body=0.0)
    sim.step(act(sim, 0, DASH, 100.0, 180.0))             # dir_rate 0.7, backwards
    assert sim.world.vel[0, 0, 0] == pytest.approx(-100 * 0.7 * 0.006 * 0.4, abs=1e-5)


def test_kick_power_100_from_0_7_m_ahead():
    sim = quiet_sim()
    sim.place_player(LEFT, 1, 0.0, 0.0, body=0.0)
    sim.place_ball(0.7, 0.0)
    sim.step(act(sim, 0, KICK, 100.0, 0.0))
    dist = 0.7 - P.player_size - P.ball_size              # 0.315
    ep = 100 * P.kick_power_rate * (1 - 0.25 * 0 - 0.25 * dist / P.kickable_margin)   # 2.39625
    assert ep == pytest.approx(2.39625)
    assert sim.world.ball_pos[0, 0] == pytest.approx(0.7 + ep, abs=1e-4)
    assert sim.world.ball_vel[0, 0] == pytest.approx(ep * P.ball_decay, abs=1e-4)
    for k in range(1, 4):                                 # then it decays geometrically
        sim.step(Actions.idle(1, 1))
        expected = 0.7 + ep * sum(P.ball_decay ** i for i in range(k + 1))
        assert sim.world.ball_pos[0, 0] == pytest.approx(expected, abs=1e-3)


def test_kick_is_refused_when_not_kickable():
    sim = quiet_sim()
    sim.place_player(LEFT, 1, 0.0, 0.0)
    sim.place_ball(P.kickable_distance + 0.01, 0.0)
    report = sim.step(act(sim, 0, KICK, 100.0, 0.0))
    assert report.refused[0, 0] == 1 and not report.kicked.any()
    assert sim.world.ball_pos[0, 0] == pytest.approx(P.kickable_distance + 0.01)


def test_turn_90_at_rest_and_while_moving():
    sim = quiet_sim()
    sim.place_player(LEFT, 1, 0.0, 0.0, body=0.0)
    sim.step(act(sim, 0, TURN, 90.0))
    assert sim.world.body[0, 0] == pytest.approx(90.0)
    sim.place_player(LEFT, 1, 0.0, 0.0, body=0.0, vx=0.5)
    sim.step(act(sim, 0, TURN, 90.0))
    assert sim.world.body[0, 0] == pytest.approx(90.0 / (1 + P.inertia_moment * 0.5), abs=1e-4)   # 25.714


def test_stamina_effort_recovery_after_300_dashes():
    sim = quiet_sim()
    sim.place_player(LEFT, 1, 0.0, 0.0)
    st, eff, rec, cap = P.stamina_max, 1.0, 1.0, P.stamina_capacity
    for _ in range(300):
        sim.place_player(LEFT, 1, 0.0, 0.0)               # keep it on the field; stamina is what we test
        sim.world.stamina[0, 0], sim.world.effort[0, 0] = np.float32(st), np.float32(eff)
        sim.step(act(sim, 0, DASH, 100.0, 0.0))
        power = min(100.0, st)
        st -= power
        if st <= P.recover_dec_thr * P.stamina_max:
            rec = max(rec - P.recover_dec, P.recover_min)
        if st <= P.effort_dec_thr * P.stamina_max:
            eff = max(eff - P.effort_dec, P.effort_min)
        if st >= P.effort_inc_thr * P.stamina_max:
            eff = min(eff + P.effort_inc, 1.0)
        inc = min(rec * P.stamina_inc_max, P.stamina_max - st, cap)
        st += inc
        cap -= inc
        st, eff = float(np.float32(st)), float(np.float32(eff))
    w = sim.world
    assert w.stamina[0, 0] == pytest.approx(st, abs=0.5)
    assert w.effort[0, 0] == pytest.approx(eff, abs=1e-4)
    assert w.recovery[0, 0] == pytest.approx(rec, abs=1e-4)
    assert w.capacity[0, 0] == pytest.approx(cap, abs=1.0)
    # 300 dashes cost 30000 against 45 a cycle back: the player is exhausted and slowed down
    assert rec < 1.0 and eff < 1.0 and st < P.recover_dec_thr * P.stamina_max


def test_collision_pushes_apart_and_reverses_velocity():
    sim = quiet_sim(n_left=1, n_right=1)
    w = sim.world
    sim.place_player(LEFT, 1, 0.0, 0.0, vx=0.3)
    sim.place_player(RIGHT, 1, 1.0, 0.0, vx=-0.3)
    sim.step(Actions.idle(1, 2))
    # they would stand 0.4 apart; each is pushed back 0.1 to touching distance 0.6
    assert w.pos[0, 1, 0] - w.pos[0, 0, 0] == pytest.approx(2 * P.player_size, abs=1e-5)
    assert w.pos[0, 0, 0] == pytest.approx(0.2, abs=1e-5)
    # v after the move is 0.3 * decay = 0.12, then reversed and scaled by -0.1
    assert w.vel[0, 0, 0] == pytest.approx(-0.1 * 0.3 * P.player_decay, abs=1e-6)
    assert w.vel[0, 1, 0] == pytest.approx(0.1 * 0.3 * P.player_decay, abs=1e-6)


def test_ball_player_collision():
    sim = quiet_sim()
    sim.place_player(LEFT, 1, 0.0, 0.0)
    sim.place_ball(1.0, 0.0, vx=-0.8)
    sim.step(Actions.idle(1, 1))
    w = sim.world
    d = w.ball_pos[0, 0] - w.pos[0, 0, 0]
    assert d == pytest.approx(P.player_size + P.ball_size, abs=1e-5)
    assert w.ball_vel[0, 0] == pytest.approx(-0.1 * -0.8 * P.ball_decay, abs=1e-5)
    assert w.last_touch[0] == LEFT


def test_move_only_when_the_play_mode_allows_it_and_in_the_team_frame():
    sim = Simulator(batch=1, n_left=1, n_right=1, noise=NoiseConfig.off())
    a = Actions.idle(1, 2)
    a.kind[0, :] = MOVE
    a.arg1[0, :], a.arg2[0, :] = -10.0, 5.0
    sim.step(a)                                          # before_kick_off: obeyed
    assert tuple(sim.world.pos[0, 0]) == pytest.approx((-10.0, 5.0))
    assert tuple(sim.world.pos[0, 1]) == pytest.approx((10.0, -5.0))   # the right team's frame is turned
    sim.set_play_mode('play_on')
    a.arg1[0, :] = -20.0
    report = sim.step(a)
    assert (report.refused[0] == 3).all()
    assert sim.world.pos[0, 0, 0] == pytest.approx(-10.0)


def test_noise_is_deterministic_with_a_seed():
    def run(seed):
        sim = Simulator(batch=4, n_left=2, n_right=2, seed=seed)
        sim.set_play_mode('play_on')
        sim.place_ball(0.5, 0.0)
        a = Actions.idle(4, 4)
        a.kind[:] = DASH
        a.arg1[:] = 80.0
        a.kind[:, 0], a.arg1[:, 0] = KICK, 100.0
        for _ in range(20):
            sim.step(a)
        return sim.world.pos.copy(), sim.world.ball_pos.copy()
    p1, b1 = run(7)
    p2, b2 = run(7)
    p3, _ = run(8)
    assert np.array_equal(p1, p2) and np.array_equal(b1, b2)
    assert not np.array_equal(p1, p3)
    # and the noise is there: the four worlds differ from one another
    assert not np.allclose(p1[0], p1[1])


def test_copy_gives_the_same_future():
    sim = Simulator(batch=2, n_left=1, n_right=1, seed=3)
    sim.set_play_mode('play_on')
    a = Actions.idle(2, 2)
    a.kind[:] = DASH
    a.arg1[:] = 100.0
    for _ in range(5):
        sim.step(a)
    twin = sim.copy()
    for _ in range(10):
        sim.step(a)
        twin.step(a)
    assert np.array_equal(sim.world.pos, twin.world.pos)


@pytest.mark.parametrize('kind, a1, a2', [(DASH, np.nan, 0.0), (DASH, 100.0, np.inf), (TURN, -np.inf, 0.0),
                                          (KICK, 100.0, np.nan), (CATCH, np.nan, 0.0), (MOVE, np.nan, 0.0)])
def test_a_command_with_an_argument_that_is_not_finite_is_refused_whole(kind, a1, a2):
    """np.clip keeps a NaN, which would spread to the player's position and stamina: the command is refused,
    its extras too, and the caller's arrays are left as they were."""
    sim = quiet_sim()
    sim.place_player(LEFT, 1, 0.0, 0.0, body=0.0)
    sim.place_ball(0.7, 0.0)                              # kickable
    a = act(sim, 0, kind, a1, a2)
    a.turn_neck[0, 0], a.change_view[0, 0] = 30.0, WIDE
    before = sim.world.copy()
    report = sim.step(a)
    assert REFUSED_REASONS[report.refused[0, 0]] == 'not_finite' and not report.kicked.any()
    w = sim.world
    for name in ('pos', 'vel', 'body', 'neck', 'stamina', 'view_width', 'counts', 'ball_pos'):
        assert np.array_equal(getattr(w, name), getattr(before, name)), name
    assert a.kind[0, 0] == kind and a.turn_neck[0, 0] == 30.0 and a.change_view[0, 0] == WIDE


def test_an_infinite_turn_neck_refuses_the_command_an_unused_nan_argument_does_not():
    sim = quiet_sim()
    sim.place_player(LEFT, 1, 0.0, 0.0, body=0.0)
    a = act(sim, 0, DASH, 100.0, 0.0)
    a.turn_neck[0, 0] = -np.inf
    report = sim.step(a)
    assert report.refused[0, 0] == NOT_FINITE
    assert sim.world.vel[0, 0].tolist() == [0.0, 0.0] and sim.world.neck[0, 0] == 0.0
    report = sim.step(act(sim, 0, TURN, 30.0, np.nan))   # a turn has no second argument
    assert report.refused[0, 0] == 0 and sim.world.body[0, 0] == pytest.approx(30.0)


@pytest.mark.parametrize('field, value', [('kind', 6), ('kind', -1), ('change_view', 3), ('change_view', -2)])
def test_a_hand_built_command_out_of_the_tables_is_refused_whole_as_unknown(field, value):
    """Trainers build the Actions arrays themselves: a body kind or a view width no table has would be
    ignored without a word (kind) or index past the view tables (change_view) a cycle later."""
    sim = quiet_sim()
    sim.place_player(LEFT, 1, 0.0, 0.0, body=0.0)
    a = act(sim, 0, DASH, 100.0, 0.0)
    a.turn_neck[0, 0] = 30.0
    getattr(a, field)[0, 0] = value
    before = sim.world.copy()
    for _ in range(3):                                    # the view tables are read at the next visual
        report = sim.step(a)
        assert REFUSED_REASONS[report.refused[0, 0]] == 'unknown_command'
        sim.percept_messages()
    for name in ('vel', 'neck', 'view_width', 'counts'):
        assert np.array_equal(getattr(sim.world, name), getattr(before, name)), name
    assert getattr(a, field)[0, 0] == value


@pytest.mark.parametrize('place, name', [
    (lambda sim: sim.place_player(LEFT, 1, np.nan, 0.0), 'x'),
    (lambda sim: sim.place_player(LEFT, 1, 0.0, 0.0, body=np.inf), 'body'),
    (lambda sim: sim.place_player(LEFT, 1, 0.0, 0.0, vy=-np.inf), 'vy'),
    (lambda sim: sim.place_ball(0.0, np.nan), 'y'),
    (lambda sim: sim.place_ball(0.0, 0.0, vx=np.inf), 'vx'),
])
def test_placing_a_value_that_is_not_finite_is_a_value_error_naming_it(place, name):
    sim = quiet_sim()
    before = sim.world.copy()
    with pytest.raises(ValueError, match=rf'^{name} must be finite'):
        place(sim)
    assert np.array_equal(sim.world.pos, before.pos) and np.array_equal(sim.world.ball_pos, before.ball_pos)
