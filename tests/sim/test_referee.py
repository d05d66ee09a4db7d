"""The referee: goals, balls out over each line, set plays, kick-offs and halves."""
import numpy as np
import pytest

from il_msgs_py.contract import PLAY_MODES
from il_sim.core.params import NoiseConfig, ServerParams
from il_sim.core.physics import CATCH, CATCH_NOT_ALLOWED, DASH, KICK, TURN, Actions
from il_sim.core.sim import Simulator
from il_sim.core.state import LEFT, RIGHT

P = ServerParams()


def mode(sim, b=0):
    return PLAY_MODES[sim.world.play_mode[b]]


def kick_sim(ball_x, ball_y, body, players=(1, 1), params=P):
    """Left player 1 stands behind the ball facing `body` and kicks it hard; the rest stand aside."""
    sim = Simulator(batch=1, n_left=players[0], n_right=players[1], params=params, noise=NoiseConfig.off())
    sim.set_play_mode('play_on')
    for u in range(1, players[1] + 1):
        sim.place_player(RIGHT, u, 0.0, -30.0 + 3 * u)
    r = np.radians(body)
    sim.place_player(LEFT, 1, ball_x - 0.5 * np.cos(r), ball_y - 0.5 * np.sin(r), body=body)
    sim.place_ball(ball_x, ball_y)
    a = Actions.idle(1, sim.world.n_players)
    a.kind[0, 0], a.arg1[0, 0] = KICK, 100.0
    return sim, a


def run_until_change(sim, first_action, limit=200):
    start = mode(sim)
    sim.step(first_action)
    idle = Actions.idle(1, sim.world.n_players)
    for _ in range(limit):
        if mode(sim) != start:
            return
        sim.step(idle)
    raise AssertionError(f'play mode stayed {start}')


def test_goal_counts_and_restarts_with_the_conceding_team():
    sim, a = kick_sim(45.0, 0.0, 0.0)
    run_until_change(sim, a)
    assert mode(sim) == 'goal_l'
    assert sim.world.score[0].tolist() == [1, 0]
    idle = Actions.idle(1, 2)
    report_goals = [sim.step(idle).goals.sum() for _ in range(P.after_goal_wait)]
    assert mode(sim) == 'kick_off_r'
    assert sim.world.ball_pos[0].tolist() == [0.0, 0.0]
    assert sum(report_goals) == 0                          # the goal is counted once


def test_ball_wide_of_the_post_is_a_goal_kick_not_a_goal():
    sim, a = kick_sim(45.0, 9.0, 8.0)
    run_until_change(sim, a)
    assert mode(sim) == 'goal_kick_r'
    assert sim.world.score[0].tolist() == [0, 0]
    assert sim.world.ball_pos[0, 0] == pytest.approx(P.field.pitch_length / 2 - P.field.goal_area_length)
    assert sim.world.ball_pos[0, 1] == pytest.approx(P.field.goal_area_width / 2)


def test_corner_when_the_defenders_touched_it_last():
    sim2, a2 = kick_sim(45.0, -12.0, -5.0)
    sim2.step(a2)
    sim2.world.last_touch[0] = RIGHT                       # as if deflected by a defender
    run_until_change(sim2, Actions.idle(1, 2))
    assert mode(sim2) == 'corner_kick_l'
    m = P.corner_kick_margin
    corner = [P.field.pitch_length / 2 - m, -(P.field.pitch_width / 2 - m)]
    assert sim2.world.ball_pos[0].tolist() == pytest.approx(corner)


def test_kick_in_to_the_other_side_at_the_crossing_point():
    sim, a = kick_sim(10.0, 30.0, 90.0)
    run_until_change(sim, a)
    assert mode(sim) == 'kick_in_r'
    assert sim.world.ball_pos[0, 1] == pytest.approx(P.field.pitch_width / 2)
    assert sim.world.ball_pos[0, 0] == pytest.approx(10.0, abs=0.5)


def test_set_play_keeps_opponents_away_and_restarts_on_the_owners_kick():
    sim = Simulator(batch=1, n_left=1, n_right=1, noise=NoiseConfig.off())
    sim.set_play_mode('kick_in_l')
    sim.place_ball(0.0, 34.0)
    sim.place_player(LEFT, 1, -0.5, 34.0, body=0.0)
    sim.place_player(RIGHT, 1, 2.0, 33.0)
    sim.step(Actions.idle(1, 2))
    d = np.linalg.norm(sim.world.pos[0, 1] - sim.world.ball_pos[0])
    assert d == pytest.approx(P.set_play_clearance, abs=1e-4)
    a = Actions.idle(1, 2)
    a.kind[0, 1], a.arg1[0, 1] = KICK, 100.0              # the opponent may not kick (and is far anyway)
    sim.step(a)
    assert mode(sim) == 'kick_in_l'
    a = Actions.idle(1, 2)
    a.kind[0, 0], a.arg1[0, 0], a.arg2[0, 0] = KICK, 50.0, -90.0
    sim.step(a)
    assert mode(sim) == 'play_on'
    assert sim.world.ball_pos[0, 1] < 34.0                 # it moved on the kick's own cycle


def test_untaken_set_play_is_dropped_and_players_beyond_the_margin_come_back():
    params = ServerParams(drop_ball_time=5)
    sim = Simulator(batch=1, n_left=2, n_right=1, params=params, noise=NoiseConfig.off())
    sim.set_play_mode('kick_in_r')
    sim.place_ball(10.0, 34.0)
    sim.place_player(LEFT, 1, 300.0, -3.0)                 # far beyond the goal line
    sim.place_player(LEFT, 2, -20.0, -90.0)                # beyond the touch line
    sim.place_player(RIGHT, 1, 10.0, 35.0)                 # the taker, which never kicks
    idle = Actions.idle(1, 3)
    for _ in range(4):
        sim.step(idle)
    assert mode(sim) == 'kick_in_r' and sim.world.pos[0, 0, 0] == pytest.approx(300.0)
    sim.step(idle)
    assert mode(sim) == 'play_on'
    hx = P.field.pitch_length / 2 + P.field.pitch_margin
    hy = P.field.pitch_width / 2 + P.field.pitch_margin
    assert sim.world.pos[0, 0].tolist() == pytest.approx([hx, -3.0])
    assert sim.world.pos[0, 1].tolist() == pytest.approx([-20.0, -hy])
    assert sim.world.pos[0, 2].tolist() == pytest.approx([10.0, 35.0])   # inside the margin: left alone
    assert sim.world.ball_pos[0].tolist() == pytest.approx([10.0, 34.0])


def test_before_kick_off_then_kick_off_then_halves_and_time_over():
    params = ServerParams(half_time=30, kick_off_wait=3)
    sim = Simulator(batch=1, n_left=1, n_right=1, params=params, noise=NoiseConfig.off())
    idle = Actions.idle(1, 2)
    modes = []
    for _ in range(70):
        sim.step(idle)
        modes.append((int(sim.world.cycle[0]), mode(sim), int(sim.world.half[0])))
    assert modes[1] == (2, 'before_kick_off', 1)
    assert modes[2] == (3, 'kick_off_l', 1)
    assert (30, 'before_kick_off', 2) in modes
    assert (33, 'kick_off_r', 2) in modes
    assert modes[-1] == (60, 'time_over', 2)
    # nothing moves once time is over
    before = sim.world.pos.copy()
    sim.step(idle)
    assert int(sim.world.cycle[0]) == 60 and np.array_equal(before, sim.world.pos)


def test_kick_off_puts_players_back_in_their_own_half():
    sim = Simulator(batch=1, n_left=1, n_right=1, noise=NoiseConfig.off())
    sim.place_player(LEFT, 1, 5.0, 3.0)
    sim.place_player(RIGHT, 1, -7.0, 0.0)
    sim.step(Actions.idle(1, 2))
    assert mode(sim) == 'kick_off_l'
    assert sim.world.pos[0, 0, 0] < 0 < sim.world.pos[0, 1, 0]


def test_goalie_catch_in_its_area_only():
    sim = Simulator(batch=1, n_left=1, n_right=1, noise=NoiseConfig.off())
    sim.set_play_mode('play_on')
    sim.place_player(RIGHT, 1, 50.0, 0.0, body=180.0)
    sim.place_player(LEFT, 1, 0.0, 20.0)
    sim.place_ball(49.2, 0.0)
    a = Actions.idle(1, 2)
    a.kind[0, 1], a.arg1[0, 1] = CATCH, 0.0
    sim.step(a)
    assert mode(sim) == 'free_kick_r'
    assert sim.world.goalie_holds[0] == 1
    # outside its own penalty area the same catch is refused
    sim.set_play_mode('play_on')
    sim.place_player(RIGHT, 1, 0.0, 0.0, body=180.0)
    sim.place_ball(-0.8, 0.0)
    report = sim.step(a)
    assert report.refused[0, 1] == 4 and mode(sim) == 'play_on'


def goalie_before_the_ball(side, out_from_line=2.5, params=None):
    """The goalie (player 1) of `side`, out_from_line m from its goal line into the field (negative: behind
    it), facing the field with the ball 0.8 m in front of it; the other team's player 1 stands far away.
    Returns the sim, the goalie's index and the goalie's catch straight ahead."""
    sim = Simulator(batch=1, n_left=1, n_right=1, params=params, noise=NoiseConfig.off())
    sim.set_play_mode('play_on')
    ahead = 1.0 if side == LEFT else -1.0                  # the direction the goalie faces, along x
    x = -ahead * (P.field.pitch_length / 2 - out_from_line)
    sim.place_player(side, 1, x, 0.0, body=0.0 if side == LEFT else 180.0)
    sim.place_player(1 - side, 1, 0.0, 20.0)
    sim.place_ball(x + ahead * 0.8, 0.0)
    g = sim.world.index(side, 1)
    catch = Actions.idle(1, 2)
    catch.kind[0, g], catch.arg1[0, g] = CATCH, 0.0
    return sim, g, catch


def caught_by_goalie(side, params=None):
    """goalie_before_the_ball, 2.5 m out, after its catch. Returns the sim and the goalie's index."""
    sim, g, catch = goalie_before_the_ball(side, params=params)
    sim.step(catch)
    assert mode(sim) == ('free_kick_l' if side == LEFT else 'free_kick_r') and sim.world.goalie_holds[0] == g
    return sim, g


def held_ball_offset(sim, g):
    """Where the ball is from the goalie's centre, in the goalie's body frame (along, across)."""
    rel = sim.world.ball_pos[0] - sim.world.pos[0, g]
    b = np.radians(sim.world.body[0, g])
    return (rel[0] * np.cos(b) + rel[1] * np.sin(b), -rel[0] * np.sin(b) + rel[1] * np.cos(b))


def test_both_goalies_kick_a_caught_ball_equally_hard():
    """The caught ball lies just in front of the goalie (touching it), so a full-power kick straight ahead is
    a full-power kick for either side's goalie, not one that finds the ball in no direction at its centre."""
    speeds = []
    for side in (LEFT, RIGHT):
        sim, g = caught_by_goalie(side)
        assert held_ball_offset(sim, g) == pytest.approx((P.player_size + P.ball_size, 0.0), abs=1e-5)
        a = Actions.idle(1, 2)
        a.kind[0, g], a.arg1[0, g] = KICK, 100.0
        sim.step(a)
        assert mode(sim) == 'play_on' and sim.world.goalie_holds[0] == -1
        speeds.append(float(np.linalg.norm(sim.world.ball_vel[0])))
    # power 100, straight ahead, no distance beyond touching: 100 * kick_power_rate = ball_accel_max
    assert speeds == pytest.approx([P.ball_accel_max * P.ball_decay] * 2, rel=1e-5)


def test_a_held_ball_moves_with_the_goalie_until_the_half_ends():
    sim, _ = caught_by_goalie(LEFT, params=ServerParams(half_time=20))    # at (-50, 0), the ball at -49.2
    start = sim.world.pos[0, 0].copy()
    for kind, arg in [(DASH, 100.0)] * 3 + [(TURN, 90.0)] + [(DASH, 100.0)] * 3:
        a = Actions.idle(1, 2)
        a.kind[0, 0], a.arg1[0, 0] = kind, arg
        sim.step(a)
        assert mode(sim) == 'free_kick_l'
        assert held_ball_offset(sim, 0) == pytest.approx((P.player_size + P.ball_size, 0.0), abs=1e-5)
        assert sim.world.ball_vel[0].tolist() == [0.0, 0.0]
    assert np.linalg.norm(sim.world.pos[0, 0] - start) > 1.0     # it did carry the ball somewhere
    while mode(sim) == 'free_kick_l':
        sim.step(Actions.idle(1, 2))
    assert mode(sim) == 'before_kick_off' and sim.world.goalie_holds[0] == -1   # the half ended the hold


@pytest.mark.parametrize('side', [LEFT, RIGHT])
def test_a_goalie_behind_its_goal_line_cannot_catch(side):
    """Its own penalty area lies in front of its goal line; behind the line the same catch is refused."""
    for out_from_line, allowed in ((0.5, True), (-0.5, False)):
        sim, g, catch = goalie_before_the_ball(side, out_from_line)
        report = sim.step(catch)
        assert (mode(sim) != 'play_on') == allowed and (report.refused[0, g] == CATCH_NOT_ALLOWED) != allowed


@pytest.mark.parametrize('sign', [1.0, -1.0])
@pytest.mark.parametrize('y0, vy, goal', [
    (6.0, 1.8, True),      # meets the line at |y| 6.85, inside the post (7.01), ends at 7.8: a goal
    (8.5, -2.2, False),    # meets the line at |y| 7.31, outside the post, ends at 6.3: out over the end line
])
def test_a_goal_is_judged_where_the_ball_crosses_the_goal_line(sign, y0, vy, goal):
    sim = Simulator(batch=1, n_left=1, n_right=1, noise=NoiseConfig.off())
    sim.set_play_mode('play_on')
    sim.place_player(LEFT, 1, 0.0, -20.0)
    sim.place_player(RIGHT, 1, 0.0, 20.0)
    vx = 2.3 if vy > 0 else 2.0
    sim.place_ball(sign * 51.5, y0, sign * vx, vy)
    report = sim.step(Actions.idle(1, 2))
    post = P.field.goal_width / 2
    at_line = y0 + vy * (P.field.pitch_length / 2 + P.ball_size - 51.5) / vx
    # the cases are what they say: each ball ends on the other side of the post from where it crossed
    assert (abs(at_line) <= post) == goal and (abs(y0 + vy) <= post) != goal
    attacker = 'l' if sign > 0 else 'r'
    defender = 'r' if sign > 0 else 'l'
    assert mode(sim) == (f'goal_{attacker}' if goal else f'goal_kick_{defender}')
    assert report.goals.sum() == int(goal)


def test_simultaneous_kicks_give_either_team_the_last_touch_at_random():
    """A left and a right player kick the ball in the same cycle, in 2000 worlds: the last touch goes to each
    team about half the time (the server processes players in a shuffled order), the same for a seed."""
    def last_touch(seed):
        sim = Simulator(batch=2000, n_left=1, n_right=1, noise=NoiseConfig.off(), seed=seed)
        sim.set_play_mode('play_on')
        sim.place_player(LEFT, 1, -0.5, 0.0, body=0.0)
        sim.place_player(RIGHT, 1, 0.5, 0.0, body=180.0)
        sim.place_ball(0.0, 0.0)
        a = Actions.idle(2000, 2)
        a.kind[:] = KICK
        a.arg1[:] = 50.0
        report = sim.step(a)
        assert report.kicked.all()
        return sim.world.last_touch.copy()
    touch = last_touch(5)
    assert set(touch.tolist()) == {LEFT, RIGHT}
    assert 0.45 < np.mean(touch == LEFT) < 0.55          # 0.5 +- 4.5 standard deviations
    assert np.array_equal(touch, last_touch(5))


def seen_by_left_1(sim, first_action, cycles):
    """What left player 1 perceives after each of `cycles` steps (first_action, then idling): the play mode
    and the referee's words it heard."""
    idle = Actions.idle(1, sim.world.n_players)
    seen = []
    for t in range(cycles):
        sim.step(first_action if t == 0 else idle)
        p = sim.percept_messages(0)[0]
        seen.append((p.play_mode, [h.message for h in p.hear if h.sender == 'referee']))
    return seen


def assert_seen_for(seen, first, wait, then):
    """Mode `first` is seen in exactly `wait` cycles in a row from the first step, announced as it begins, and
    `then` follows it, announced too."""
    assert [m for m, _ in seen[:wait + 1]] == [first] * wait + [then]
    assert seen[0][1] == [first] and all(not heard for _, heard in seen[1:wait]) and seen[wait][1] == [then]


@pytest.mark.parametrize('wait', [1, P.after_goal_wait])
def test_a_goal_is_seen_for_after_goal_wait_cycles(wait):
    sim, a = kick_sim(51.0, 0.0, 0.0, params=ServerParams(after_goal_wait=wait))   # in the goal in one cycle
    assert_seen_for(seen_by_left_1(sim, a, wait + 1), 'goal_l', wait, 'kick_off_r')


@pytest.mark.parametrize('wait', [1, P.drop_ball_time])
def test_an_untaken_kick_in_is_seen_for_drop_ball_time_cycles(wait):
    sim, a = kick_sim(10.0, 33.5, 90.0, params=ServerParams(drop_ball_time=wait))  # over the line in one cycle
    assert_seen_for(seen_by_left_1(sim, a, wait + 1), 'kick_in_r', wait, 'play_on')


def test_an_untaken_free_kick_after_a_catch_is_seen_for_drop_ball_time_cycles():
    sim, g, catch = goalie_before_the_ball(LEFT, params=ServerParams(drop_ball_time=3))
    assert_seen_for(seen_by_left_1(sim, catch, 4), 'free_kick_l', 3, 'play_on')
