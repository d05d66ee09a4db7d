"""The visual and body sensors (il_sim.core.vision) against rcssserver's rules, on hand-built worlds."""
import math

import numpy as np
import pytest

from il_msgs_py.contract import PLAY_MODES
from il_msgs_py.messages import Percept
from il_sim.core import vision
from il_sim.core.params import NoiseConfig, ServerParams
from il_sim.core.state import NARROW, NORMAL, WIDE, WorldBatch
from il_sim.core.vision import FLAG_NAMES, LINE_NAMES

P = ServerParams()
NOISE = NoiseConfig()
EXACT = NoiseConfig(vision=False)
FAR = (0.0, -200.0)   # somewhere nobody looks


def world(batch=1, n_left=1, n_right=1, observer=(0.0, 0.0), body=0.0, neck=0.0, view=NORMAL):
    """Player 0 (left 1) at `observer`; every other player and the ball far away, at rest."""
    w = WorldBatch.new(batch, n_left, n_right, P)
    w.pos[:] = FAR
    w.pos[:, 0] = observer
    w.body[:, 0], w.neck[:, 0], w.view_width[:, 0] = body, neck, view
    w.ball_pos[:] = FAR
    return w


def polar(origin, deg, dist):
    return (origin[0] + dist * math.cos(math.radians(deg)), origin[1] + dist * math.sin(math.radians(deg)))


def see(w, noise=NOISE, seed=0, **kw):
    return vision.compute_visual(w, P, noise, np.random.default_rng(seed), **kw)


def q(v, step):
    return round(v / step) * step


def quant_dist(d, qstep):
    """rcssserver's calcQuantDist in double precision."""
    return q(math.exp(q(math.log(d), qstep)), 0.1)


# ---- the view cone ----------------------------------------------------------------------------------

@pytest.mark.parametrize('view, half', [(NARROW, 22.5), (NORMAL, 45.0), (WIDE, 90.0)])
@pytest.mark.parametrize('neck', [0.0, 60.0, -90.0])
def test_cone_edges_for_ball_and_players(view, half, neck):
    body = 30.0
    face = body + neck
    for rel, inside in ((half - 0.1, True), (half + 0.1, False), (-(half - 0.1), True), (-(half + 0.1), False)):
        w = world(observer=(1.0, 2.0), body=body, neck=neck, view=view)
        w.ball_pos[0] = polar((1.0, 2.0), face + rel, 10.0)
        w.pos[0, 1] = polar((1.0, 2.0), face + rel, 12.0)
        v = see(w)
        assert v.ball_in_cone[0, 0] == inside and v.ball_seen[0, 0] == inside, (rel, view, neck)
        assert v.players_in_cone[0, 0, 1] == inside and v.players_seen[0, 0, 1] == inside
        if inside:
            assert v.ball_dir[0, 0] == round(rel)
            assert v.players_dir[0, 0, 1] == round(rel)


def test_flag_cone_edge():
    # 'f c' is at the origin: from (-10, 0) it lies at global direction 0
    for face, inside in ((44.9, True), (45.1, False), (-44.9, True), (-45.1, False)):
        v = see(world(observer=(-10.0, 0.0), body=face))
        j = FLAG_NAMES.index('f c')
        assert v.flags_seen[0, 0, j] == inside
        if inside:
            assert v.flags_dir[0, 0, j] == round(-face)
            assert v.flags_dist[0, 0, j] == pytest.approx(10.0)


def test_nothing_seen_but_the_objects_in_the_cone():
    v = see(world(observer=(0.0, 0.0), body=0.0))
    names = {FLAG_NAMES[j] for j in np.flatnonzero(v.flags_seen[0, 0])}
    assert 'g r' in names and 'f c' in names and 'g l' not in names and 'f t 0' not in names
    assert not v.ball_seen[0, 0] and not v.players_seen[0, 0].any()


# ---- objects outside the cone, within visible_distance ------------------------------------------------

@pytest.mark.parametrize('dist, sensed', [(2.9, True), (3.1, False)])
def test_behind_within_visible_distance_is_sensed_without_identity(dist, sensed):
    w = world(observer=(10.0, 5.0), body=0.0)
    w.ball_pos[0] = polar((10.0, 5.0), 170.0, dist)
    w.pos[0, 1] = polar((10.0, 5.0), -150.0, dist)
    w.ball_vel[0] = (0.5, 0.0)
    v = see(w)
    assert v.ball_seen[0, 0] == sensed and not v.ball_in_cone[0, 0] and not v.ball_has_chg[0, 0]
    assert v.players_seen[0, 0, 1] == sensed and not v.players_in_cone[0, 0, 1]
    assert not v.players_team_known[0, 0, 1] and not v.players_unum_known[0, 0, 1]
    if sensed:
        assert v.ball_dist[0, 0] == pytest.approx(quant_dist(dist, 0.1)) and v.ball_dir[0, 0] == 170.0
        assert v.players_dist[0, 0, 1] == pytest.approx(quant_dist(dist, 0.1))
        assert v.players_dir[0, 0, 1] == -150.0
        see_msg = percept(w, v)[0].see
        assert see_msg.ball.in_cone is False and see_msg.ball.distchg is None and see_msg.ball.dirchg is None
        (pl,) = see_msg.players
        assert (pl.side, pl.unum, pl.distchg, pl.dirchg, pl.body_dir, pl.head_dir, pl.in_cone) == \
            (None, None, None, None, None, None, False)


def test_flags_behind_within_visible_distance_are_not_reported():
    # 'f c' 2 m behind the player
    v = see(world(observer=(2.0, 0.0), body=0.0))
    assert not v.flags_seen[0, 0, FLAG_NAMES.index('f c')]


def test_direction_straight_behind_is_180_not_minus_180():
    w = world(observer=(0.0, 0.0), body=0.0)
    w.ball_pos[0] = (-2.0, -0.01)           # -179.7 degrees, rounds to -180
    v = see(w)
    assert v.ball_seen[0, 0] and v.ball_dir[0, 0] == 180.0


# ---- quantisation -----------------------------------------------------------------------------------

# by hand: ln 8.2 = 2.1041 -> 2.1 -> e^2.1 = 8.166 -> 8.2;  ln 30 = 3.4012 -> 3.4 -> e^3.4 = 29.96 -> 30.0;
# ln 0.5 = -0.6931 -> -0.7 -> e^-0.7 = 0.4966 -> 0.5;  ln 25.3 = 3.2308 -> 3.2 -> e^3.2 = 24.53 -> 24.5;
# with the flags' step 0.01: ln 25.3 -> 3.23 -> e^3.23 = 25.28 -> 25.3;  ln 44.4 = 3.7932 -> 3.79 ->
# e^3.79 = 44.26 -> 44.3 (the ball's step: 3.8 -> e^3.8 = 44.70 -> 44.7)
@pytest.mark.parametrize('d, ball, flag', [(8.2, 8.2, 8.2), (30.0, 30.0, 30.0), (0.5, 0.5, 0.5),
                                           (25.3, 24.5, 25.3), (44.4, 44.7, 44.3)])
def test_quantised_distances_by_hand(d, ball, flag):
    assert quant_dist(d, 0.1) == pytest.approx(ball) and quant_dist(d, 0.01) == pytest.approx(flag)
    # the ball at d straight ahead; 'f c' at d straight ahead
    w = world(observer=(-d, 0.0), body=0.0)
    w.ball_pos[0] = (0.0, 0.0)
    v = see(w)
    assert v.ball_dist[0, 0] == pytest.approx(ball, abs=1e-5)
    assert v.flags_dist[0, 0, FLAG_NAMES.index('f c')] == pytest.approx(flag, abs=1e-5)


def test_quantised_distances_follow_the_formula_and_lie_on_the_grid():
    rng = np.random.default_rng(3)
    B = 400
    w = world(batch=B)
    d = rng.uniform(0.2, 90.0, B).astype(np.float32)
    ang = rng.uniform(-40, 40, B).astype(np.float32)
    w.pos[:, 0] = 0.0
    w.ball_pos[:, 0], w.ball_pos[:, 1] = d * np.cos(np.radians(ang)), d * np.sin(np.radians(ang))
    w.pos[:, 1, 0], w.pos[:, 1, 1] = w.ball_pos[:, 0], -w.ball_pos[:, 1]
    v = see(w)
    assert v.ball_in_cone[:, 0].all() and v.players_in_cone[:, 0, 1].all()
    for got in (v.ball_dist[:, 0], v.players_dist[:, 0, 1], v.flags_dist[v.flags_seen]):
        assert np.allclose(got * 10, np.rint(got * 10), atol=1e-3)
    true = np.hypot(w.ball_pos[:, 0].astype(np.float64), w.ball_pos[:, 1])
    expect = np.array([quant_dist(x, 0.1) for x in true])
    # float32 may differ from double only within ~1e-6 of a step boundary of ln(d): at most rarely
    assert np.mean(np.abs(v.ball_dist[:, 0] - expect) < 1e-4) >= 0.99
    assert np.allclose(v.ball_dir[:, 0], np.rint(ang), atol=1)
    assert (v.ball_dir[:, 0] == np.rint(v.ball_dir[:, 0])).all()


# ---- distchg and dirchg -----------------------------------------------------------------------------

@pytest.mark.parametrize('ball_vel, self_vel, dist_chg, dir_chg', [
    ((1.0, 0.0), (0.0, 0.0), 1.0, 0.0),       # moving away: Q(1/10, 0.02) * 10 = +1.0
    ((-0.6, 0.0), (0.0, 0.0), -0.6, 0.0),     # approaching (-0.05 would round to -0.04: rint is half-even)
    ((0.0, 0.5), (0.0, 0.0), 0.0, 2.9),       # across to the left (counter-clockwise): deg(0.5/10) = 2.86 -> 2.9
    ((0.0, -0.5), (0.0, 0.0), 0.0, -2.9),     # across to the right
    ((0.0, 0.0), (0.0, 0.5), 0.0, -2.9),      # the observer moves left: the ball drifts right
    ((0.3, 0.0), (0.3, 0.0), 0.0, 0.0),       # moving together
])
def test_ball_changes(ball_vel, self_vel, dist_chg, dir_chg):
    w = world(observer=(0.0, 0.0), body=0.0)
    w.ball_pos[0], w.ball_vel[0], w.vel[0, 0] = (10.0, 0.0), ball_vel, self_vel
    v = see(w)
    assert v.ball_has_chg[0, 0]
    assert v.ball_dist_chg[0, 0] == pytest.approx(dist_chg, abs=1e-5)
    assert v.ball_dir_chg[0, 0] == pytest.approx(dir_chg, abs=1e-5)


def test_player_changes_and_body_head_directions():
    w = world(observer=(0.0, 0.0), body=20.0, neck=-20.0)
    w.pos[0, 1], w.vel[0, 1] = (10.0, 0.0), (0.0, 0.5)
    w.body[0, 1], w.neck[0, 1] = 90.0, 30.0
    v = see(w)
    assert v.players_unum_known[0, 0, 1]     # team and number known: changes and directions given
    assert v.players_dist_chg[0, 0, 1] == 0.0 and v.players_dir_chg[0, 0, 1] == pytest.approx(2.9)
    assert v.players_body_dir[0, 0, 1] == 90.0 and v.players_head_dir[0, 0, 1] == 120.0
    w.body[0, 1], w.neck[0, 1] = -170.0, -40.0    # face -210 = 150
    v = see(w)
    assert v.players_body_dir[0, 0, 1] == -170.0 and v.players_head_dir[0, 0, 1] == 150.0


def test_far_ball_loses_its_changes_with_the_unum_probability():
    B = 3000
    w = world(batch=B, observer=(-30.0, 0.0))
    w.ball_pos[:] = (0.0, 0.0)                  # d' = 30: changes dropped with probability 0.5
    v = see(w)
    assert v.ball_in_cone[:, 0].all() and abs(v.ball_has_chg[:, 0].mean() - 0.5) < 0.05
    w.pos[:, 0] = (-12.0, 0.0)
    assert see(w).ball_has_chg[:, 0].all()
    w.pos[:, 0] = (-45.0, 0.0)
    assert not see(w).ball_has_chg[:, 0].any()


# ---- identity loss ----------------------------------------------------------------------------------

@pytest.mark.parametrize('d', [15.0, 30.0, 50.0, 70.0])
def test_identity_loss_frequencies(d):
    B = 4000
    w = world(batch=B, observer=(-35.0, 0.0))
    w.pos[:, 1] = (-35.0 + d, 0.0)
    v = see(w, seed=11)
    assert v.players_in_cone[:, 0, 1].all()
    team, unum = v.players_team_known[:, 0, 1].mean(), v.players_unum_known[:, 0, 1].mean()
    dq = quant_dist(d, 0.1)
    p_team = min(max((dq - P.team_far_length) / (P.team_too_far_length - P.team_far_length), 0.0), 1.0)
    p_unum = min(max((dq - P.unum_far_length) / (P.unum_too_far_length - P.unum_far_length), 0.0), 1.0)
    assert abs(team - (1 - p_team)) < 0.03 and abs(unum - (1 - p_team) * (1 - p_unum)) < 0.03
    assert not (v.players_unum_known & ~v.players_team_known).any()
    if d == 15.0:
        assert team == 1.0 and unum == 1.0
    if d == 30.0:
        assert team == 1.0 and abs(unum - 0.5) < 0.03
    if d == 50.0:
        assert unum == 0.0 and abs(team - 0.53) < 0.03    # d' = 49.4: team lost with probability 0.47
    if d == 70.0:
        assert team == 0.0 and unum == 0.0


def test_identity_in_messages():
    B = 64
    w = world(batch=B, observer=(-35.0, 0.0), n_right=2)
    w.pos[:, 1] = (15.0, 0.0)       # 50 m: unum always lost, team half the time
    w.pos[:, 2] = (-5.0, 1.0)       # 30 m, the right's player 2
    v = see(w)
    body = vision.body_sense(w, P)
    sides = set()
    for b in range(B):
        me = vision.percept_messages(w, v, body, {b: [0]})[(b, 0)]
        far, mid = me.see.players
        assert far.unum is None and far.distchg is None and far.body_dir is None
        sides.add(far.side)
        assert mid.side == 'right' and mid.unum in (2, None)
        assert (mid.distchg is None) == (mid.unum is None) == (mid.head_dir is None)
    assert sides == {'right', None}


# ---- lines ------------------------------------------------------------------------------------------

def lines_seen(v, b=0, p=0):
    return {LINE_NAMES[j]: (float(v.lines_dist[b, p, j]), float(v.lines_dir[b, p, j]))
            for j in np.flatnonzero(v.lines_seen[b, p])}


def test_line_straight_ahead():
    assert lines_seen(see(world(observer=(0.0, 0.0), body=0.0))) == {'l r': (52.5, 0.0)}
    assert lines_seen(see(world(observer=(0.0, 0.0), body=180.0))) == {'l l': (52.5, 0.0)}
    # ln 34 = 3.5264 -> 3.53 -> e^3.53 = 34.12 -> 34.1 (quantize_step_l)
    assert lines_seen(see(world(observer=(0.0, 0.0), body=-90.0))) == {'l b': (pytest.approx(34.1), 0.0)}
    assert lines_seen(see(world(observer=(0.0, 0.0), body=-90.0), EXACT)) == {'l b': (34.0, 0.0)}


def test_line_at_an_angle_gives_the_face_direction():
    # from the centre facing 30 degrees the line of sight meets 'l r' at y = 52.5 tan 30 = 30.3 (< 34)
    got = lines_seen(see(world(body=30.0)))
    assert got == {'l r': (pytest.approx(quant_dist(52.5 / math.cos(math.radians(30)), 0.01)), -30.0)}
    # facing 45 degrees from the centre the line of sight leaves through the top line (52.5 > 34) ...
    got = lines_seen(see(world(body=45.0)))
    assert got == {'l t': (pytest.approx(quant_dist(34.0 / math.cos(math.radians(45)), 0.01)), 45.0)}
    # ... and from (20, 0) through 'l r' at 32.5 / cos 45 (the neck counts: body 15, neck 30)
    got = lines_seen(see(world(observer=(20.0, 0.0), body=15.0, neck=30.0)))
    assert got == {'l r': (pytest.approx(quant_dist(32.5 / math.cos(math.radians(45)), 0.01)), -45.0)}
    # face = normal - dir: 0 - (-45) = 45 for 'l r', 90 - 45 = 45 for 'l t'


def test_lines_exact_and_face_recovery():
    rng = np.random.default_rng(5)
    B = 500
    w = world(batch=B)
    w.pos[:, 0, 0], w.pos[:, 0, 1] = rng.uniform(-50, 50, B), rng.uniform(-32, 32, B)
    w.body[:, 0] = rng.uniform(-180, 180, B)
    w.neck[:, 0] = rng.uniform(-90, 90, B)
    v = see(w, EXACT)
    inside_normal = {'l l': 180.0, 'l r': 0.0, 'l t': 90.0, 'l b': -90.0}
    for b in range(B):
        got = lines_seen(v, b)
        assert len(got) == 1     # inside the pitch exactly one (the one the line of sight leaves through)
        (name, (dist, d)), = got.items()
        face = float(w.body[b, 0] + w.neck[b, 0])
        assert (inside_normal[name] - d - face + 180.0) % 360.0 - 180.0 == pytest.approx(0.0, abs=1e-3)
        x, y = float(w.pos[b, 0, 0]), float(w.pos[b, 0, 1])
        hx, hy = x + dist * math.cos(math.radians(face)), y + dist * math.sin(math.radians(face))
        assert max(abs(hx) - 52.5, abs(hy) - 34.0) == pytest.approx(0.0, abs=1e-3)


def test_outside_the_pitch_up_to_two_lines():
    got = lines_seen(see(world(observer=(-60.0, 0.0), body=0.0)))
    assert got == {'l l': (7.5, 0.0), 'l r': (pytest.approx(112.2), 0.0)}   # 112.5 quantised
    assert lines_seen(see(world(observer=(-60.0, 0.0), body=180.0))) == {}
    # beyond the bottom touch line, looking up and a little right: 'l r' is never reached, 'l b' and 'l t'
    got = lines_seen(see(world(observer=(0.0, -40.0), body=80.0)))
    assert set(got) == {'l t', 'l b'} and got['l b'][1] == 10.0 and got['l t'][1] == 10.0


# ---- when visuals arrive ----------------------------------------------------------------------------

@pytest.mark.parametrize('view, interval', [(NARROW, 1), (NORMAL, 2), (WIDE, 3)])
def test_visual_interval_per_view_mode(view, interval):
    w = world(batch=2)
    w.view_width[:] = view
    arrivals = []
    for cycle in range(1, 13):
        predicted = vision.visual_due(w, P)
        due = vision.advance_view_phase(w, P)
        assert (due == predicted).all() and due.shape == (2, 2)
        if due[0, 0]:
            arrivals.append(cycle)
    assert arrivals == list(range(interval, 13, interval))
    assert (w.view_phase < interval).all()


def test_only_due_observers_are_computed():
    rng = np.random.default_rng(2)
    B, n = 6, 3
    w = WorldBatch.new(B, n, n, P)
    w.pos[:] = rng.uniform(-30, 30, (B, 2 * n, 2))
    w.vel[:] = rng.normal(0, 0.3, (B, 2 * n, 2))
    w.body[:] = rng.uniform(-180, 180, (B, 2 * n))
    w.ball_pos[:] = rng.uniform(-10, 10, (B, 2))
    due = rng.random((B, 2 * n)) < 0.5
    full = see(w, EXACT)
    part = see(w, EXACT, due=due)
    again = see(w, EXACT, due=due, out=see(w, EXACT))   # reusing another batch's arrays
    assert again.flags_seen.shape == full.flags_seen.shape
    for name in vision._OUT_NAMES:
        f, p_, a = getattr(full, name), getattr(part, name), getattr(again, name)
        np.testing.assert_array_equal(p_[due], f[due], err_msg=name)
        np.testing.assert_array_equal(a[due], f[due], err_msg=name)
        if p_.dtype == bool:
            assert not p_[~due].any() and not a[~due].any(), name
    none = see(w, EXACT, due=np.zeros_like(due), out=full)
    assert none is full and not none.flags_seen.any() and not none.players_seen.any()
    one = see(w, EXACT, worlds=[4])
    for name in vision._OUT_NAMES:
        np.testing.assert_array_equal(getattr(one, name)[0], getattr(see(w, EXACT), name)[4], err_msg=name)
    assert one.row(4) == 0


# ---- noise switches and determinism -----------------------------------------------------------------

def match_world(B=8, n=11, seed=4):
    rng = np.random.default_rng(seed)
    w = WorldBatch.new(B, n, n, P)
    w.pos[:] = rng.uniform((-52, -34), (52, 34), (B, 2 * n, 2))
    w.vel[:] = rng.normal(0, 0.3, (B, 2 * n, 2))
    w.body[:] = rng.uniform(-180, 180, (B, 2 * n))
    w.neck[:] = rng.uniform(-90, 90, (B, 2 * n))
    w.view_width[:] = rng.integers(0, 3, (B, 2 * n))
    w.ball_pos[:] = rng.uniform((-52, -34), (52, 34), (B, 2))
    w.ball_vel[:] = rng.normal(0, 1, (B, 2))
    return w


def test_same_seed_same_percepts():
    w = match_world()
    a, b, c = see(w, seed=7), see(w, seed=7), see(w, seed=8)
    for name in vision._OUT_NAMES:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert (a.players_unum_known != c.players_unum_known).any()
    body = vision.body_sense(w, P)
    assert vision.percept_messages(w, a, body, {3: None}) == vision.percept_messages(w, b, body, {3: None})


@pytest.mark.parametrize('noise', [NOISE, EXACT])
def test_percepts_made_for_several_worlds_at_once_are_each_worlds_own(noise):
    """A trainer asks for the percepts of some players in many worlds in one call: each is the percept made
    for its world and player alone, in the order asked, whatever the others asked with it."""
    w = match_world()
    w.cycle[:] = np.arange(8) + 40
    w.play_mode[5] = PLAY_MODES.index('kick_in_l')
    due = np.random.default_rng(1).random((8, 22)) < 0.6
    v, body = see(w, noise, due=due), vision.body_sense(w, P)
    from il_msgs_py.messages import Heard
    heard = {(5, 3): (Heard(sender='left', unum=2, dir=-30.0, message='offensive'),)}
    asked = {6: [4, 0, 21], 1: None, 5: [3], 2: []}
    made = vision.percept_messages(w, v, body, asked, heard)
    assert list(made) == [(6, 4), (6, 0), (6, 21)] + [(1, p) for p in range(22)] + [(5, 3)]
    for (b, p), m in made.items():
        assert m == vision.percept_messages(w, v, body, {b: [p]}, heard)[(b, p)]
        assert (m.cycle, m.play_mode, m.unum) == (40 + b, PLAY_MODES[w.play_mode[b]], p % 11 + 1)
        assert (m.see is not None) == due[b, p]
    assert made[(5, 3)].hear == heard[(5, 3)] and made[(6, 4)].hear == ()
    assert sum(m.see is not None for m in made.values()) > 10


def test_vision_off_is_exact():
    w = world(observer=(1.0, -2.0), body=10.0, neck=5.0)
    w.ball_pos[0], w.ball_vel[0], w.vel[0, 0] = polar((1.0, -2.0), 27.3456, 8.2345), (0.3, -0.2), (0.1, 0.05)
    w.pos[0, 1] = polar((1.0, -2.0), 15.0 - 31.25, 69.0)     # far: with noise the team would be lost
    w.body[0, 1], w.neck[0, 1] = 33.3, 12.1
    v = see(w, EXACT)
    assert v.exact and v.digits is None
    assert v.ball_dist[0, 0] == pytest.approx(8.2345, abs=1e-4)
    assert v.ball_dir[0, 0] == pytest.approx(12.3456, abs=1e-3)
    e = np.array([math.cos(math.radians(27.3456)), math.sin(math.radians(27.3456))])
    rv = np.array([0.3 - 0.1, -0.2 - 0.05])
    assert v.ball_dist_chg[0, 0] == pytest.approx(rv @ e, abs=1e-5)
    assert v.ball_dir_chg[0, 0] == pytest.approx(math.degrees((e[0] * rv[1] - e[1] * rv[0]) / 8.2345), abs=1e-4)
    assert v.players_team_known[0, 0, 1] and v.players_unum_known[0, 0, 1]
    assert v.players_dist[0, 0, 1] == pytest.approx(69.0, abs=1e-4)
    assert v.players_dir[0, 0, 1] == pytest.approx(-31.25, abs=1e-3)
    assert v.players_body_dir[0, 0, 1] == pytest.approx(33.3 - 15.0, abs=1e-4)
    assert v.players_head_dir[0, 0, 1] == pytest.approx(45.4 - 15.0, abs=1e-4)
    j = FLAG_NAMES.index('g r')
    assert v.flags_seen[0, 0, j]
    assert v.flags_dist[0, 0, j] == pytest.approx(math.hypot(51.5, 2.0), abs=1e-4)
    assert v.flags_dir[0, 0, j] == pytest.approx(math.degrees(math.atan2(2.0, 51.5)) - 15.0, abs=1e-3)
    msg = percept(w, v)[0].see
    assert msg.ball.dist == pytest.approx(8.2345, abs=1e-4) and msg.players[0].unum == 1


# ---- body sense and messages ------------------------------------------------------------------------

def test_body_sense():
    w = world(body=30.0, neck=-20.4)
    w.vel[0, 0] = (0.3, 0.3)                    # 0.4243 at 45 degrees: relative to the face (9.6) 35.4
    w.stamina[0, 0], w.effort[0, 0] = 7945.4, 0.9
    s = vision.body_sense(w, P)
    assert s.speed[0, 0] == pytest.approx(0.42) and s.speed_dir[0, 0] == 35.0
    assert s.head_angle[0, 0] == -20.0 and s.stamina[0, 0] == 7945.0 and s.effort[0, 0] == pytest.approx(0.9)
    assert s.speed[0, 1] == 0.0 and s.speed_dir[0, 1] == 0.0     # at rest
    m = percept(w, see(w))[0].body
    assert (m.speed, m.speed_dir, m.head_angle, m.stamina, m.view_width) == (0.42, 35.0, -20.0, 7945.0, 'normal')
    assert m.counts == dict.fromkeys(m.counts, 0) and len(m.counts) == 8


def percept(w, v, b=0, heard=None):
    """Every player's percept of world b, in index order; heard: player index -> messages."""
    heard = {(b, p): h for p, h in (heard or {}).items()}
    return list(vision.percept_messages(w, v, vision.body_sense(w, P), {b: None}, heard).values())


def test_percept_messages_round_trip_and_see_only_when_due():
    w = match_world(B=2)
    w.cycle[:] = 17
    due = np.zeros((2, 22), bool)
    due[1, ::3] = True
    v = see(w, due=due)
    from il_msgs_py.messages import Heard
    heard = {4: (Heard(sender='referee', unum=None, dir=None, message='play_on'),)}
    msgs = percept(w, v, b=1, heard=heard)
    assert len(msgs) == 22
    for p, m in enumerate(msgs):
        assert (m.side, m.unum, m.cycle) == (('left', 'right')[p >= 11], p % 11 + 1, 17)
        assert (m.see is not None) == due[1, p]
        assert m.hear == heard.get(p, ())
        assert Percept.decode(m.to_json()) == m
        if m.see is not None:
            assert [f.name for f in m.see.flags] == [FLAG_NAMES[j] for j in np.flatnonzero(v.flags_seen[1, p])]
            assert len(m.see.players) == v.players_seen[1, p].sum()
            assert len(m.see.lines) == v.lines_seen[1, p].sum() <= 2
            for f in m.see.flags:
                assert round(f.dist, 1) == f.dist and f.dir == round(f.dir)


@pytest.mark.parametrize('noise', [NOISE, EXACT])
def test_lines_inside_shortcut_matches_the_server_rule(noise):
    rng = np.random.default_rng(9)
    N = 3000
    ox, oy = rng.uniform(-52.4, 52.4, N).astype(np.float32), rng.uniform(-33.9, 33.9, N).astype(np.float32)
    ox[:10], oy[:10] = 0.0, 0.0
    face = rng.uniform(-180, 180, N).astype(np.float32)
    face[:8] = (0.0, 90.0, 180.0, -90.0, 45.0, -135.0, 32.9237, 179.99)
    cf, sf = np.cos(np.radians(face)).astype(np.float32), np.sin(np.radians(face)).astype(np.float32)
    c = vision._consts(P)
    outs = []
    for fn in (vision._lines, vision._lines_general):
        o = vision._Out({k: np.empty((N, 4), bool if k == 'lines_seen' else np.float32)
                         for k in ('lines_seen', 'lines_dist', 'lines_dir')})
        fn(ox, oy, face, cf, sf, c, not noise.vision, o)
        outs.append(o)
    fast, general = outs
    np.testing.assert_array_equal(fast.lines_seen, general.lines_seen)
    assert (fast.lines_seen.sum(1) == 1).all()
    m = general.lines_seen
    np.testing.assert_allclose(fast.lines_dist[m], general.lines_dist[m], rtol=1e-5)
    np.testing.assert_allclose(fast.lines_dir[m], general.lines_dir[m], atol=1e-3)
