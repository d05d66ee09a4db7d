"""The player-side world model against the simulator core's ground truth.

Main test: a 3 v 3 world in play_on with hand-placed players doing scripted dashes, turns, neck turns and
kicks (every noise on); every player's percept and command go into its own WorldModel, which is compared
with the truth in that player's team frame (errors printed with -s). Then small scenarios: the mirrored
frame of the right team, temporal decay and the remembered last opponent, dead reckoning without visuals,
sightings without numbers, our own kick, collisions, a ball sensed behind and one gone from near the player,
speed, and the import rule.
"""
import copy
import math
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from il_msgs_py.messages import Command, Dash, Kick, Turn
from il_sim.core import physics
from il_sim.core.sim import Simulator
from il_sim.core.state import LEFT, RIGHT, VIEW_WIDTHS
from il_skills.world_model import MAX_GAP_CYCLES, WorldModel, normalize_angle

N_LEFT = N_RIGHT = 3
PLACES = {  # (side, unum): global x, y, body
    (LEFT, 1): (-40.0, 0.0, 0.0), (LEFT, 2): (-15.0, 12.0, -30.0), (LEFT, 3): (5.0, -20.0, 120.0),
    (RIGHT, 1): (42.0, 3.0, 180.0), (RIGHT, 2): (12.0, -6.0, 150.0), (RIGHT, 3): (-8.0, 18.0, -100.0),
}
_KIND = {Dash: physics.DASH, Turn: physics.TURN, Kick: physics.KICK}


def actions_of(commands: list[Command | None]) -> physics.Actions:
    a = physics.Actions.idle(1, len(commands))
    for p, c in enumerate(commands):
        if c is None:
            continue
        if c.body is not None:
            a.kind[0, p] = _KIND[type(c.body)]
            if isinstance(c.body, Turn):
                a.arg1[0, p] = c.body.moment
            else:
                a.arg1[0, p], a.arg2[0, p] = c.body.power, c.body.direction
        if c.turn_neck is not None:
            a.turn_neck[0, p] = c.turn_neck
        if c.change_view is not None:
            a.change_view[0, p] = VIEW_WIDTHS.index(c.change_view)
    return a


def scripted(sim: Simulator, p: int, t: int, rng: np.random.Generator) -> Command:
    """A busy player: runs, turns, looks around, kicks the ball when it truly can; turns back towards the
    middle when near the edge (the script may peek at the truth, the world model may not)."""
    w = sim.world
    x, y = (float(v) for v in w.pos[0, p])
    body, neck = float(w.body[0, p]), float(w.neck[0, p])
    neck_cmd = None
    if t % 5 == 0:
        target = float(rng.choice([-60.0, -20.0, 0.0, 30.0, 70.0]))
        neck_cmd = target - neck
    bx, by = (float(v) for v in w.ball_pos[0])
    if math.hypot(bx - x, by - y) < 1.0:
        return Command(cycle=t, body=Kick(float(rng.uniform(20, 80)), float(rng.uniform(-90, 90))),
                       turn_neck=neck_cmd)
    if abs(x) > 45.0 or abs(y) > 28.0:
        home = math.degrees(math.atan2(-y, -x))
        turn = normalize_angle(home - body)
        if abs(turn) > 20.0:
            return Command(cycle=t, body=Turn(turn), turn_neck=neck_cmd)
        return Command(cycle=t, body=Dash(80.0), turn_neck=neck_cmd)
    phase = (t + 7 * p) % 24
    if phase < 9:
        body_cmd = Dash(float(rng.uniform(30.0, 100.0)), float(rng.choice([0.0, 0.0, 45.0, -90.0])))
    elif phase in (10, 16):
        body_cmd = Turn(float(rng.uniform(-120.0, 120.0)))
    elif phase < 14:
        body_cmd = Dash(100.0)
    else:
        body_cmd = None
    return Command(cycle=t, body=body_cmd, turn_neck=neck_cmd)


def truth(sim: Simulator, p: int) -> tuple[float, float, float]:
    """Position and body direction of player p in its own team frame."""
    w = sim.world
    s = 1.0 if p < N_LEFT else -1.0
    x, y = (float(v) for v in w.pos[0, p])
    return s * x, s * y, normalize_angle(float(w.body[0, p]) + (0.0 if s > 0 else 180.0))


def ball_truth(sim: Simulator, p: int) -> tuple[float, float]:
    s = 1.0 if p < N_LEFT else -1.0
    return s * float(sim.world.ball_pos[0, 0]), s * float(sim.world.ball_pos[0, 1])


def run_match(seed: int, cycles: int = 200) -> dict[str, list[float]]:
    """Errors of every player's model against the truth, per cycle from cycle 5 on (by then every player
    has had a visual)."""
    sim = Simulator(batch=1, n_left=N_LEFT, n_right=N_RIGHT, seed=seed)
    sim.set_play_mode('play_on')
    for (side, unum), (x, y, b) in PLACES.items():
        sim.place_player(side, unum, x, y, b)
    sim.place_ball(-10.0, 5.0, 1.2, -0.4)
    rng = np.random.default_rng(seed + 100)
    P = N_LEFT + N_RIGHT
    models = [WorldModel('left' if p < N_LEFT else 'right', (p % N_LEFT) + 1) for p in range(P)]
    last = [None] * P
    err = {k: [] for k in ('pos', 'pos_left', 'pos_right', 'pos_visual', 'dir', 'dir_visual', 'ball', 'ball_all',
                           'ball_vel', 'player_rel')}
    for t in range(cycles):
        percepts = sim.percept_messages(0)
        for p in range(P):
            wm = models[p]
            wm.update(percepts[p], last[p])
            if t < 5:
                continue
            s = 1.0 if p < N_LEFT else -1.0
            tx, ty, tb = truth(sim, p)
            me = wm.me
            e = math.hypot(me.x - tx, me.y - ty)
            de = abs(normalize_angle(me.body - tb))
            err['pos'].append(e)
            err['pos_left' if p < N_LEFT else 'pos_right'].append(e)
            err['dir'].append(de)
            if percepts[p].see is not None:
                err['pos_visual'].append(e)
                err['dir_visual'].append(de)
            bx, by = ball_truth(sim, p)
            if math.hypot(bx - tx, by - ty) < 20.0 and wm.ball is not None:
                be = math.hypot(wm.ball.x - bx, wm.ball.y - by)
                err['ball_all'].append(be)
                if wm.ball.conf > 0.5:      # seen within the last 13 cycles, not contradicted since
                    err['ball'].append(be)
                if wm.ball.last_seen == wm.cycle:
                    bvx, bvy = (s * float(v) for v in sim.world.ball_vel[0])
                    err['ball_vel'].append(math.hypot(wm.ball.vx - bvx, wm.ball.vy - bvy))
            for tr in wm.players:       # players seen in this cycle with their identity
                if tr.last_seen == wm.cycle and tr.unum is not None and tr.side is not None:
                    q = sim.world.index(LEFT if (tr.side == 'us') == (p < N_LEFT) else RIGHT, tr.unum)
                    gx, gy = (s * float(v) for v in sim.world.pos[0, q])
                    err['player_rel'].append(math.hypot(tr.x - gx, tr.y - gy) / math.hypot(gx - tx, gy - ty))
        last = [scripted(sim, p, t, rng) for p in range(P)]
        sim.step(actions_of(last))
    return err


@pytest.fixture(scope='module')
def errors() -> dict[str, np.ndarray]:
    runs = [run_match(seed) for seed in (1, 2, 3)]
    return {k: np.concatenate([r[k] for r in runs]) for k in runs[0]}


def test_localisation_against_truth(errors):
    e = errors

    def stats(k, unit, f='.3f'):
        a = e[k]
        return f'mean {a.mean():{f}} {unit}, 95% {np.percentile(a, 95):{f}}, max {a.max():{f}} (n={len(a)})'

    print('\n3 v 3, 200 cycles x 3 seeds, every noise on, errors against the truth in each team frame:')
    rows = (('pos', 'm', 'self position, every cycle'), ('pos_visual', 'm', '  cycles with a visual'),
            ('pos_left', 'm', '  left players'), ('pos_right', 'm', '  right players'),
            ('dir', 'deg', 'body direction, every cycle'), ('dir_visual', 'deg', '  cycles with a visual'),
            ('ball', 'm', 'ball within 20 m, conf > 0.5'), ('ball_all', 'm', '  any conf'),
            ('ball_vel', 'm/cycle', 'ball velocity, seen within 20 m'),
            ('player_rel', 'x dist', 'identified players seen now (error / distance)'))
    for k, unit, label in rows:
        print(f'  {label:48s} {stats(k, unit)}')
    assert e['pos'].mean() < 0.15 and e['pos'].max() < 0.6
    assert e['pos_right'].mean() < 0.15          # the mirrored frame localises as well
    assert e['dir'].mean() < 0.6 and e['dir_visual'].max() < 2.0
    assert e['dir'].max() < 15.0                  # after a big turn (10 % turn noise) before the next visual
    assert e['ball'].mean() < 0.4 and e['ball'].max() < 2.0
    assert e['ball_vel'].mean() < 0.1
    assert e['player_rel'].mean() < 0.05 and np.percentile(e['player_rel'], 95) < 0.1


# ---------------------------------------------------------------------------------------------------------
# smaller scenarios

def idle_world(seed: int = 0, n_left: int = N_LEFT, n_right: int = N_RIGHT) -> Simulator:
    sim = Simulator(batch=1, n_left=n_left, n_right=n_right, seed=seed)
    sim.set_play_mode('play_on')
    for side, n in ((LEFT, n_left), (RIGHT, n_right)):   # everyone far away by default, out of sight
        for unum in range(1, n + 1):
            sim.place_player(side, unum, -50.0 + 10.0 * unum if side == LEFT else 50.0 - 10.0 * unum,
                             -31.0 if side == LEFT else 31.0, 90.0)
    sim.place_ball(0.0, -33.0)
    return sim


def step_with(sim: Simulator, commands: dict[int, Command]) -> None:
    sim.step(actions_of([commands.get(p) for p in range(sim.world.n_players)]))


def test_right_team_frame_is_mirrored():
    sim = idle_world(seed=5)
    me = sim.world.index(RIGHT, 1)
    sim.place_player(RIGHT, 1, 10.0, 5.0, 180.0)
    sim.place_ball(5.0, 5.0)                       # 5 m straight ahead of it (global -x is its forward)
    wm = WorldModel('right', 1)
    assert wm.to_team(10.0, 5.0) == (-10.0, -5.0) and wm.to_global(-10.0, -5.0) == (10.0, 5.0)
    assert wm.to_team_dir(180.0) == 0.0 and wm.to_global_dir(0.0) == 180.0
    assert wm.opponent_goal == (52.5, 0.0) and wm.own_goal == (-52.5, 0.0)
    for _ in range(6):
        step_with(sim, {})
        wm.update(sim.percept_messages(0)[me])
    assert wm.me.conf > 0.5
    assert abs(wm.me.x + 10.0) < 0.2 and abs(wm.me.y + 5.0) < 0.2, wm.me
    assert abs(normalize_angle(wm.me.body)) < 1.0, wm.me
    assert abs(wm.ball.x + 5.0) < 0.4 and abs(wm.ball.y + 5.0) < 0.3, wm.ball
    dist, direction = wm.ball_relative()
    assert abs(dist - 5.0) < 0.6 and abs(direction) < 3.0


def test_confidence_decays_out_of_view_and_last_opponent_is_remembered():
    sim = idle_world(seed=6)
    me = sim.world.index(LEFT, 1)
    sim.place_player(LEFT, 1, 0.0, 0.0, 0.0)
    sim.place_player(RIGHT, 2, 10.0, 2.0, 180.0)
    decay = 0.9
    wm = WorldModel('left', 1, decay=decay)
    for _ in range(4):
        step_with(sim, {})
        wm.update(sim.percept_messages(0)[me])
    opp = [t for t in wm.opponents if t.unum == 2]
    assert len(opp) == 1 and abs(opp[0].x - 10.0) < 1.0 and abs(opp[0].y - 2.0) < 0.5
    # turn round: the opponent is behind, 10 m away, out of view
    cmd = Command(cycle=int(sim.world.cycle[0]), body=Turn(180.0))
    step_with(sim, {me: cmd})
    wm.update(sim.percept_messages(0)[me], cmd)
    last_seen = wm.opponents[0].last_seen
    dropped_at = None
    for _ in range(40):
        step_with(sim, {})
        wm.update(sim.percept_messages(0)[me])
        age = wm.cycle - last_seen
        opp = [t for t in wm.opponents if t.unum == 2]
        if decay ** age >= wm.conf_floor:
            assert len(opp) == 1 and opp[0].conf == pytest.approx(decay ** age)
            assert abs(opp[0].x - 10.0) < 1.0       # still where it was seen (it stood still)
        else:
            assert not opp
            dropped_at = dropped_at or age
        last = wm.last_opponent
        assert last is not None and last.unum == 2 and last.side == 'them' and abs(last.x - 10.0) < 1.0
        assert last.conf == pytest.approx(decay ** age)
    assert dropped_at == math.ceil(math.log(wm.conf_floor) / math.log(decay))


def test_a_percept_far_ahead_or_behind_in_time_is_taken_in_at_once_and_sensibly():
    """A percept stamped 10^12 cycles on (a forged stamp, or a simulator resumed from a checkpoint) costs one
    bounded prediction, not a loop over every cycle of the gap; the clock going back keeps every age, so that
    no confidence rises above 1 (nor 0.95 ** -10^12 overflows a float)."""
    sim = idle_world(seed=6)
    me = sim.world.index(LEFT, 1)
    sim.place_player(LEFT, 1, 0.0, 0.0, 0.0)
    sim.place_player(RIGHT, 2, 10.0, 2.0, 180.0)
    sim.place_ball(5.0, -1.0)
    wm = WorldModel('left', 1)
    for _ in range(4):
        step_with(sim, {})
        wm.update(sim.percept_messages(0)[me])
    assert wm.ball is not None and wm.ball.conf == 1.0 and any(t.unum == 2 for t in wm.opponents)
    step_with(sim, {})
    far = sim.percept_messages(0)[me]
    predicted = []
    predict_ball = wm._predict_ball
    wm._predict_ball = lambda dt, kick: (predicted.append(dt), predict_ball(dt, kick))
    wm.update(replace(far, cycle=far.cycle + 10 ** 12, see=None))
    assert predicted == [MAX_GAP_CYCLES]            # not a loop over the 10^12 cycles of the gap
    assert wm.cycle == far.cycle + 10 ** 12 and wm.me.conf < 1e-6
    step_with(sim, {})
    back = sim.percept_messages(0)[me]
    wm.update(back)                                 # the clock went back by 10^12 - 1 cycles
    assert wm.cycle == back.cycle
    ball = wm.ball
    assert ball is not None and 0.0 <= ball.conf <= 1.0
    assert 0.0 <= wm.me.conf <= 1.0 and all(0.0 <= t.conf <= 1.0 for t in wm.opponents + wm.teammates)
    step_with(sim, {})
    wm.update(sim.percept_messages(0)[me])
    assert abs(wm.me.x) < 1.0 and abs(wm.me.y) < 1.0 and wm.me.conf >= 0.9      # and it plays on as before


def test_dead_reckoning_without_visuals():
    """Three cycles of dashing and turning on the body sense and the commands alone."""
    worst = 0.0
    for seed in range(5):
        sim = idle_world(seed=10 + seed)
        me = sim.world.index(LEFT, 2)
        sim.place_player(LEFT, 2, -20.0, 10.0, 20.0)
        wm = WorldModel('left', 2)
        for _ in range(6):
            step_with(sim, {})
            wm.update(sim.percept_messages(0)[me])
        for k, body in enumerate((Dash(100.0), Turn(40.0), Dash(80.0, 30.0))):
            cmd = Command(cycle=int(sim.world.cycle[0]), body=body, turn_neck=20.0 if k == 1 else None)
            step_with(sim, {me: cmd})
            wm.update(replace(sim.percept_messages(0)[me], see=None), cmd)
            tx, ty, tb = truth(sim, me)
            worst = max(worst, math.hypot(wm.me.x - tx, wm.me.y - ty))
            assert abs(normalize_angle(wm.me.body - tb)) < 5.0
            assert abs(wm.me.neck - float(sim.world.neck[0, me])) < 1e-3
    print(f'\ndead reckoning, 3 cycles without a visual: worst position error {worst:.3f} m')
    assert worst < 0.3


def test_sightings_without_a_number_update_the_known_track():
    """The same opponent seen first with its number, then without: one track, number kept."""
    sim = idle_world(seed=7)
    me = sim.world.index(LEFT, 1)
    sim.place_player(LEFT, 1, 0.0, 0.0, 0.0)
    sim.place_player(RIGHT, 3, 15.0, -3.0, 180.0)
    wm = WorldModel('left', 1)
    n_visual = 0
    while n_visual < 6:
        step_with(sim, {})
        percept = sim.percept_messages(0)[me]
        if percept.see is not None:
            n_visual += 1
            if n_visual > 2:        # from the third visual on, strip the number
                players = tuple(replace(p, unum=None, distchg=None, dirchg=None, body_dir=None, head_dir=None)
                                for p in percept.see.players)
                percept = replace(percept, see=replace(percept.see, players=players))
        wm.update(percept)
    near = [t for t in wm.opponents if math.hypot(t.x - 15.0, t.y + 3.0) < 5.0]
    assert len(near) == 1
    opp = near[0]
    assert opp.unum == 3 and opp.last_seen == wm.cycle and abs(opp.x - 15.0) < 1.0


def test_own_kick_is_predicted():
    """The cycle after our kick, before any visual shows the ball again, the model's ball already moves."""
    errs = []
    for seed in range(5):
        sim = idle_world(seed=20 + seed)
        me = sim.world.index(LEFT, 1)
        sim.place_player(LEFT, 1, 0.0, 0.0, 0.0)
        sim.place_ball(0.6, 0.1)
        wm = WorldModel('left', 1)
        for _ in range(6):
            step_with(sim, {})
            wm.update(sim.percept_messages(0)[me])
        assert wm.kickable()
        cmd = Command(cycle=int(sim.world.cycle[0]), body=Kick(80.0, 20.0))
        step_with(sim, {me: cmd})
        wm.update(replace(sim.percept_messages(0)[me], see=None), cmd)
        errs.append(math.hypot(wm.ball.vx - float(sim.world.ball_vel[0, 0]),
                               wm.ball.vy - float(sim.world.ball_vel[0, 1])))
    print(f'\nball velocity after our own kick, unseen: errors {np.round(errs, 3).tolist()} m/cycle')
    assert max(errs) < 0.3


def test_collisions_do_not_derail_localisation():
    """Two players run into each other (their velocities reverse, they are pushed apart)."""
    rng = np.random.default_rng(1)
    worst = 0.0
    for trial in range(12):
        sim = idle_world(seed=40 + trial)
        a, b = sim.world.index(LEFT, 1), sim.world.index(RIGHT, 1)
        sim.place_player(LEFT, 1, 0.0, 0.0, 0.0)
        sim.place_player(RIGHT, 1, 3.0, float(rng.uniform(-0.3, 0.3)), 180.0)
        models = {a: WorldModel('left', 1), b: WorldModel('right', 1)}
        last = {}
        for t in range(20):
            percepts = sim.percept_messages(0)
            for q, wm in models.items():
                wm.update(percepts[q], last.get(q))
                if t >= 3:
                    tx, ty, _ = truth(sim, q)
                    worst = max(worst, math.hypot(wm.me.x - tx, wm.me.y - ty))
            last = {q: Command(cycle=t, body=Dash(100.0)) for q in models}
            step_with(sim, last)
    print(f'\nhead-on collisions: worst position error {worst:.3f} m')
    assert worst < 0.5


def test_ball_behind_within_visible_distance():
    sim = idle_world(seed=8)
    me = sim.world.index(LEFT, 1)
    sim.place_player(LEFT, 1, -20.0, 0.0, 0.0)
    sim.place_ball(-22.0, 0.5)                     # 2 m behind: outside the cone, within visible_distance
    wm = WorldModel('left', 1)
    for _ in range(4):
        step_with(sim, {})
        percept = sim.percept_messages(0)[me]
        wm.update(percept)
        assert wm.heard == percept.hear
    assert percept.see is not None and percept.see.ball is not None and not percept.see.ball.in_cone
    assert math.hypot(wm.ball.x + 22.0, wm.ball.y - 0.5) < 0.3
    assert not wm.kickable() and wm.cycles_since_ball_seen == 0


def test_ball_and_player_gone_from_near_the_player_are_lost_at_the_next_visual():
    """Within visible_distance the ball and players are sensed in every direction, so a visual without them
    shows they are gone (an opponent took the ball away behind the player), not merely out of view."""
    sim = idle_world(seed=9)
    me = sim.world.index(LEFT, 1)
    sim.place_player(LEFT, 1, -20.0, 0.0, 0.0)
    sim.place_player(RIGHT, 2, -21.5, 1.0, 0.0)    # 1.8 m behind: outside the cone, sensed
    sim.place_ball(-19.3, 0.0)                       # at the player's feet
    wm = WorldModel('left', 1)
    for _ in range(6):
        step_with(sim, {})
        wm.update(sim.percept_messages(0)[me])
    assert wm.kickable() and wm.ball.conf > 0.5
    assert any(math.hypot(t.x + 21.5, t.y - 1.0) < 0.5 for t in wm.players)    # team unknown out of the cone
    sim.place_ball(-40.0, -10.0)                     # behind, 22 m away: out of the cone and out of reach
    sim.place_player(RIGHT, 2, -30.0, 15.0, 0.0)
    visuals = 0
    while visuals < 1:
        step_with(sim, {})
        percept = sim.percept_messages(0)[me]
        wm.update(percept)
        visuals += percept.see is not None
    assert percept.see.ball is None
    assert wm.ball.conf == 0.0 and not any(math.hypot(t.x + 21.5, t.y - 1.0) < 3.0 for t in wm.players)


def test_a_copied_model_goes_its_own_way_sharing_only_what_never_changes():
    """Trainers fork a world, models and all (copy.deepcopy): the copy starts where the model stands, takes
    its own percepts without touching the original, and shares only the parameters and landmark tables."""
    sim = Simulator(batch=1, n_left=N_LEFT, n_right=N_RIGHT, seed=3)
    sim.set_play_mode('play_on')
    for (side, unum), (x, y, b) in PLACES.items():
        sim.place_player(side, unum, x, y, b)
    sim.place_ball(-10.0, 5.0, 1.2, -0.4)
    rng = np.random.default_rng(3)
    P = N_LEFT + N_RIGHT
    models, last = [WorldModel('left' if p < N_LEFT else 'right', p % N_LEFT + 1) for p in range(P)], [None] * P

    def cycle():
        percepts = sim.percept_messages(0)
        last[:] = [scripted(sim, p, t, rng) for p in range(P)]
        sim.step(actions_of(last))
        return percepts

    for t in range(30):
        for wm, percept, cmd in zip(models, cycle(), last):
            wm.update(percept, cmd)
    wm = models[2]
    assert wm.players and wm._last_opp is not None
    twin = copy.deepcopy(wm)
    assert twin.params is wm.params and twin._flags is wm._flags and twin._tracks is not wm._tracks
    assert (twin.me, twin.ball, twin.players) == (wm.me, wm.ball, wm.players)
    assert any(twin._last_opp is tr for tr in twin._tracks) == any(wm._last_opp is tr for tr in wm._tracks)
    frozen = (wm.me, wm.ball, wm.players, wm.last_opponent)
    fed = []
    for t in range(30, 50):
        fed.append((cycle()[2], last[2]))
        twin.update(*fed[-1])
    wm._cache = {}          # recomputed from the original's own state
    assert (wm.me, wm.ball, wm.players, wm.last_opponent) == frozen != (twin.me, twin.ball, twin.players,
                                                                          twin.last_opponent)
    for percept, cmd in fed:    # the same percepts bring the original where the copy went
        wm.update(percept, cmd)
    assert (wm.me, wm.ball, wm.players, wm.last_opponent) == (twin.me, twin.ball, twin.players, twin.last_opponent)


def test_imports_only_numpy_stdlib_and_il_msgs_py():
    code = ('import sys, il_skills.world_model; '
            'bad = sorted(m for m in sys.modules if m.split(".")[0] in ("il_sim", "rclpy", "std_msgs")); '
            'print(bad); sys.exit(bool(bad))')
    r = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
