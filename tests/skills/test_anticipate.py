"""Anticipating a pass (Q-TD over the viewcone): the viewcone's state space and weights on hand-made
positions, the reward ordering, a tiny training run that must be appropriate more often than random, act()
from a world model in a small arena, weights errors, inference time."""
import time
from types import SimpleNamespace

import numpy as np
import pytest

from il_msgs_py.messages import Command, Dash, Turn
from il_skills import nets, viewcone as V
from il_skills.skills import anticipate as skill
from il_skills.skills.base import SkillError
from il_skills.training import anticipate as T

P = (0.0, 0.0)          # the passer, facing +x (0 degrees)


def at(dist, direction):
    """A point dist m from the passer, direction degrees from its facing."""
    a = np.radians(direction)
    return (float(dist * np.cos(a)), float(dist * np.sin(a)))


def state_of(features) -> int:
    """The state index that skill.features' first seven variables (arcs, learner's place) describe."""
    return V.state_index(tuple(int(x) for x in features[:6]), int(features[6]))


def test_state_space_is_5103():
    assert V.N_STATES == 3 ** 6 * 7 == 5103
    seen = set()
    for s in range(V.N_STATES):
        arcs, place = V.decode(s)
        assert V.state_index(arcs, place) == s
        assert V.mirror(V.mirror(s)) == s
        seen.add((arcs, place))
    assert len(seen) == 5103
    with pytest.raises(ValueError):
        V.decode(5103)
    with pytest.raises(ValueError):
        V.state_index((0, 0, 0, 0, 0, 3), 0)


def test_arcs():
    assert [V.arc_of(d) for d in (-44, -31, -29, -1, 0, 14, 16, 44, 45)] == [0, 0, 1, 2, 3, 3, 4, 5, 5]
    assert V.arc_of(46) == V.arc_of(-46) == V.arc_of(180) == V.OUTSIDE


def test_viewcone_weights():
    # arc 1 ([-30, -15)): a teammate at 20 m, an opponent at 10 m -> the opponent (closer) decides: 2
    # arc 4 ([15, 30)): a teammate at 12 m, an opponent at 25 m -> 1; arc 5: an opponent alone -> 2
    # the learner at 18 m in arc 3, nobody else there: unobstructed
    vc = V.viewcone(P, 0.0, at(18, 7), teammates=[at(20, -22), at(12, 22), at(8, 120)],
                    opponents=[at(10, -20), at(25, 20), at(30, 40), at(5, -90)])
    assert vc.arcs == (0, 2, 0, 1, 1, 2)
    assert vc.learner_arc == 3 and vc.unobstructed
    assert vc.neighbours() == (0, 1)
    assert vc.index == V.state_index((0, 2, 0, 1, 1, 2), 3)
    # the same, the facing turned: everything is relative to the passer's facing
    vc2 = V.viewcone(P, 90.0, at(18, 97), teammates=[at(20, 68), at(12, 112)],
                     opponents=[at(10, 70), at(25, 110), at(30, 130)])
    assert vc2.arcs == vc.arcs and vc2.learner_arc == 3
    # the learner outside the cone: place 6, never unobstructed
    out = V.viewcone(P, 0.0, at(15, 60), teammates=[at(10, 0)], opponents=[at(10, -40)])
    assert out.learner_arc == V.OUTSIDE == 6 and not out.unobstructed
    assert out.arcs == (2, 0, 0, 1, 0, 0)
    # behind another player in its arc: obstructed, the arc shows the closer one
    behind = V.viewcone(P, 0.0, at(20, 5), teammates=[], opponents=[at(10, 3)])
    assert behind.learner_arc == 3 and not behind.unobstructed and behind.blocker == V.OPPONENT
    assert behind.arcs[3] == V.OPPONENT
    # in front of an opponent of its arc: unobstructed, the learner (a teammate, 1) is the arc's weight
    front = V.viewcone(P, 0.0, at(10, 5), opponents=[at(20, 3)])
    assert front.unobstructed and front.arcs[3] == V.TEAMMATE


def test_reward_ordering():
    def r(arcs, place, **kw):
        learner = at(15, -45 + 15 * place + 7.5) if place < 6 else at(15, 70)
        mates = [at(10, -45 + 15 * i + 7.5) for i, w in enumerate(arcs) if w == 1 and i != place]
        opps = [at(10, -45 + 15 * i + 7.5) for i, w in enumerate(arcs) if w == 2 and i != place]
        return V.viewcone(P, 0.0, learner, mates, opps).reward

    best = r((0, 0, 1, 0, 0, 0), 2)                  # 0, +1, 0
    mate_one = r((0, 1, 1, 0, 0, 0), 2)
    mate_two = r((0, 1, 1, 1, 0, 0), 2)
    opp = r((0, 2, 1, 0, 0, 0), 2)
    outside = r((0, 0, 0, 0, 0, 0), 6)
    behind = V.viewcone(P, 0.0, at(20, -7), teammates=[at(10, -7)]).reward
    assert best == V.R_MAX
    assert best > mate_one > mate_two > 0 > opp
    assert outside < 0 and behind < 0 and opp < 0
    assert best > mate_two > max(opp, outside, behind)


def _model(learner, teammates=(), opponents=()):
    """A stand-in world model: the passer (left 2) at P facing +x, the learner and the others where given."""
    passer = SimpleNamespace(unum=2, x=P[0], y=P[1], body=0.0, side='us')
    mates = [passer] + [SimpleNamespace(unum=3 + i, x=x, y=y, body=None, side='us')
                        for i, (x, y) in enumerate(teammates)]
    opps = [SimpleNamespace(unum=1 + i, x=x, y=y, body=None, side='them') for i, (x, y) in enumerate(opponents)]
    me = SimpleNamespace(x=learner[0], y=learner[1])
    return SimpleNamespace(me=me, teammates=mates, players=mates + opps), passer


def test_outside_the_cone_the_state_is_read_on_the_right():
    """A learner outside the cone on the passer's left gets the state of its mirror image (on the right)
    and its actions are mirrored back: a situation and its mirror image share one state, and the same
    choice on it runs into the cone from either side."""
    mirror_y = lambda p: (p[0], -p[1])  # noqa: E731
    mates, opps = [at(10, 20)], [at(12, -35), at(20, 5)]
    right, passer = _model(at(15, -60), mates, opps)
    left, passer_l = _model(mirror_y(at(15, -60)), [mirror_y(m) for m in mates], [mirror_y(o) for o in opps])
    s_right, mirrored_right = skill.situation(right, passer)
    s_left, mirrored_left = skill.situation(left, passer_l)
    assert (mirrored_right, mirrored_left) == (False, True)
    assert s_left == s_right and V.decode(s_right)[1] == V.OUTSIDE
    assert state_of(skill.features(left, 2)) == s_left
    assert V.decode(s_right)[0] == skill.cone(right, passer).arcs == tuple(reversed(skill.cone(left, passer_l).arcs))
    # turn left (3) on the right of the cone turns the learner into it; on the left it is carried out as right
    assert [skill.world_action(a, False) for a in range(4)] == [0, 1, 2, 3]
    assert [skill.world_action(a, True) for a in range(4)] == [0, 1, 3, 2]
    # inside the cone the arc says the side: nothing is mirrored
    inside, passer_i = _model(at(15, 20), mates, opps)
    assert skill.situation(inside, passer_i) == (skill.cone(inside, passer_i).index, False)


def test_the_mirror_update_keeps_a_next_state_outside_the_cone():
    inside = V.state_index((0, 2, 0, 1, 0, 0), 1)
    inside_next = V.state_index((0, 0, 1, 0, 0, 2), 2)
    outside_next = V.state_index((0, 1, 0, 0, 2, 0), V.OUTSIDE)
    assert T.mirrored_transition(inside, 2, inside_next) == (V.mirror(inside), 3, V.mirror(inside_next))
    # outside the cone the mirror image is read on the right again: the same state
    assert T.mirrored_transition(inside, 1, outside_next) == (V.mirror(inside), 1, outside_next)
    assert T.mirrored_transition(inside, 0, None) == (V.mirror(inside), 0, None)


@pytest.fixture(scope='module')
def trained(tmp_path_factory):
    out = tmp_path_factory.mktemp('anticipate')
    t0 = time.time()
    metrics = T.train(T.Config(seed=0, out=out, iterations=4000, eval_episodes=0))
    return out, metrics, time.time() - t0


def test_tiny_training_beats_random(trained):
    out, metrics, seconds = trained
    for f in ('anticipate.npz', 'anticipate.metrics.json', 'anticipate.png'):
        assert (out / f).is_file()
    assert metrics['iterations'] >= 4000
    table = nets.QTable.load(out / 'anticipate.npz', 'anticipate')
    assert table.q.shape == (5103, 4) and table.meta['states'] == 5103
    result = T.evaluate(seed=11, episodes=100, weights_dir=out)
    print(seconds, result)
    for k in ('learned', 'random'):
        assert set(result[k]) >= {'appropriate', 'total', 'rate'} and result[k]['total'] == 400
    assert result['learned']['rate'] > result['random']['rate']
    assert result['improvement'] == pytest.approx(result['learned']['rate'] / result['random']['rate'] - 1, abs=1e-3)
    assert T.evaluate(seed=11, episodes=100, weights_dir=out) == result      # same seed, same result


def test_a_table_trained_without_evaluation_is_evaluated_on_the_default_number_of_placements(trained, monkeypatch):
    """il eval anticipate on a table made with --eval-episodes 0: the default number of placements, not none."""
    monkeypatch.setattr(T.Config, 'eval_episodes', 3)       # the default, made small for the test
    assert T.evaluate(seed=3, weights_dir=trained[0])['learned']['total'] == 12       # 4 situations a placement


def test_default_config_meets_the_paper_budget():
    assert T.Config().iterations >= 28000


def _world():
    game = T.Anticipating(1, 4, T.Config())
    rng = np.random.default_rng(3)
    game.reset(0, T.sample_situation(rng, T.Config()))
    game.warm_up([0])
    return game, game.arena.models[0][T.LEARNER]


def test_act_from_world_model(trained):
    out, _, _ = trained
    antic = skill.load(out)
    game, wm = _world()
    passer = skill.find_passer(wm, T.PASSER_UNUM)
    assert passer is not None and passer.unum == T.PASSER_UNUM
    assert skill.find_passer(wm) is not None          # also found as the teammate with the ball
    s, _ = skill.situation(wm, passer)
    assert 0 <= s < 5103
    f = skill.features(wm, T.PASSER_UNUM)
    assert f.shape == (8,) and state_of(f) == s
    cmd = antic.act(wm, {'passer': T.PASSER_UNUM})
    assert isinstance(cmd, Command) and cmd.cycle == wm.cycle
    assert cmd.body is None or isinstance(cmd.body, (Dash, Turn))
    assert cmd.change_view == 'wide'
    for a in range(4):
        c = skill.command(wm, a, passer)
        assert c.body is None or isinstance(c.body, (Dash, Turn))
    with pytest.raises(SkillError):
        antic.act(wm, {'passer': 'two'})


def test_unvisited_states_use_the_coarse_table(trained):
    out, _, _ = trained
    antic = skill.load(out)
    unvisited = np.flatnonzero(antic.table.visits.sum(1) == 0)
    assert unvisited.size > 0
    coarse = skill.fallback_table(antic.table.q, antic.table.visits)
    for s in unvisited[:50]:
        assert antic.best(int(s)) == int(np.argmax(coarse[skill.coarse_key(int(s))]))


def test_weights_errors(tmp_path):
    with pytest.raises(nets.WeightsError, match='anticipate.npz'):
        skill.load(tmp_path)
    (tmp_path / 'anticipate.npz').write_bytes(b'\x00garbage')
    with pytest.raises(nets.WeightsError, match='anticipate.npz'):
        skill.load(tmp_path)
    nets.QTable(q=np.zeros((10, 4), np.float32), visits=np.zeros((10, 4), np.int64),
                meta={}).save(tmp_path / 'anticipate.npz')
    with pytest.raises(nets.WeightsError, match='anticipate'):
        skill.load(tmp_path)
