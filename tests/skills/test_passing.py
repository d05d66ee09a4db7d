"""The learned pass skill (BPNN on teammate / opponent distance and direction, max-min receiver choice).

A tiny training run on a fixed seed (the receivers run the analytic intercept stand-in here, so that this test
does not depend on the intercept weights; the shipped weights are trained with the learned intercept) must
learn: its held-out error beats always answering the majority class, and it rates a pass to an open
teammate above one with an opponent standing on the passing lane. Then numpy/torch parity, act() from a
world model of a small arena, the max-min rule on a hand-made S, the dummy opponent, bad requests, bad
weights files, and the inference time.
"""
import math
import re

import numpy as np
import pytest

from il_msgs_py.messages import Command, Kick
from il_skills import nets
from il_skills.skills import passing as skill
from il_skills.skills.base import SkillError
from il_skills.training import passing as P
from il_skills.training.arena import Arena
from torch_twin import torch_forward
from il_sim.core.params import NoiseConfig


@pytest.fixture(scope='module')
def trained(tmp_path_factory):
    out = tmp_path_factory.mktemp('pass')
    cfg = P.Config(seed=3, out=out, episodes=600, batch=150, epochs=80, intercept='analytic', eval_episodes=0)
    metrics = P.train(cfg)
    return out, metrics


def test_tiny_training_learns(trained):
    out, m = trained
    for f in ('pass.npz', 'pass.metrics.json', 'pass.png'):
        assert (out / f).is_file()
    assert m['dataset']['situations'] >= 550
    assert 0.1 < m['dataset']['success_rate'] < 0.95          # both outcomes occur
    assert m['holdout_error'] < m['majority_error'] - 0.03, m


def test_open_teammate_beats_blocked_lane(trained):
    out, _ = trained
    p = skill.Pass.load(out)
    # teammate 15 m away 10 degrees off the body; opponent far off the lane vs standing on the lane at 7 m
    open_ = p.success(np.array([[15.0, 10.0, 30.0, 40.0]]))[0]
    blocked = p.success(np.array([[15.0, 10.0, 7.0, 0.0]]))[0]
    assert open_ > blocked + 0.2, (open_, blocked)


def test_numpy_torch_parity(trained):
    out, _ = trained
    net = nets.MLP.load(out / 'pass.npz', 'pass')
    x = np.random.default_rng(0).uniform([5, 0, 2, -90], [30, 40, 40, 90], size=(64, 4)).astype(np.float32)
    np.testing.assert_allclose(net(x), torch_forward(net, x), atol=1e-5)


def test_max_min_rule():
    # teammate 0 has the higher mean (0.7) but one bad opponent (0.2); teammate 1's worst is 0.5
    S = np.array([[0.95, 0.95, 0.2],
                  [0.5, 0.6, 0.55],
                  [0.1, 0.9, 0.9]])
    assert S[0].mean() > S[1].mean()
    assert skill.max_min(S) == 1
    with pytest.raises(ValueError):
        skill.max_min(np.zeros((0, 3)))


def _scene(n_mates=3, n_opps=2, seed=1):
    """An arena whose passer (left 1) has the ball at its feet and the others in view, after the warm-up."""
    rng = np.random.default_rng(seed)
    arena = Arena(1, 1 + n_mates, n_opps, seed=seed, noise=NoiseConfig())
    sit = P.Situation((-10.0, 0.0, 0.0), [(5.0, 6.0), (8.0, -7.0), (15.0, 1.0)][:n_mates],
                      [(0.0, 2.0), (20.0, 10.0)][:n_opps])
    P.place(arena, [sit], rng)
    P.warm_up(arena, 4)
    return arena, arena.models[0][0]


def test_choose_receiver_and_act(trained):
    out, _ = trained
    p = skill.Pass.load(out)
    arena, wm = _scene()
    assert wm.kickable()
    mates, opps = skill.known(wm.teammates), skill.known(wm.opponents)
    assert len(mates) == 3 and len(opps) == 2
    chosen, S = p.choose_receiver(wm, mates, opps)
    assert S.shape == (3, 2) and ((S >= 0) & (S <= 1)).all()
    assert chosen is mates[skill.max_min(S)]
    cmd = p.act(wm, {})
    assert isinstance(cmd, Command) and isinstance(cmd.body, Kick) and cmd.cycle == wm.cycle
    assert 0 < cmd.body.power <= 100 and -180 <= cmd.body.direction <= 180
    # a named target: the kick goes its way
    target = next(t for t in mates if t.unum == 3)
    cmd = p.act(wm, {'target': 3})
    _, tdir = wm.relative(target.x, target.y)
    assert abs(cmd.body.direction - tdir) < 20.0
    with pytest.raises(SkillError):
        p.act(wm, {'target': 9})
    # the kick, carried out, sends the ball towards the chosen teammate
    arena.step({(0, 0): cmd})
    v = arena.sim.world.ball_vel[0]
    assert abs(math.degrees(math.atan2(v[1], v[0])) - math.degrees(math.atan2(-7.0, 18.0))) < 15.0


def test_no_opponents_uses_dummy_and_no_teammate_raises(trained):
    out, _ = trained
    p = skill.Pass.load(out)
    arena, wm = _scene(n_mates=2, n_opps=0)
    chosen, S = p.choose_receiver(wm, skill.known(wm.teammates), [])
    assert S.shape == (2, 1)
    x = skill.features(wm, chosen, None)
    assert x[2] == skill.DUMMY_DISTANCE and abs(x[3]) == skill.DUMMY_DIRECTION
    with pytest.raises(SkillError):
        p.choose_receiver(wm, [], [])
    arena, wm = _scene(n_mates=0, n_opps=1)
    with pytest.raises(SkillError, match='no teammate'):
        p.act(wm, {})


def test_a_pass_without_a_target_goes_to_a_candidate_beyond_the_least_distance(trained):
    """The pass skill and the individual layer pick the receiver among the same teammates (`candidates`), so a
    target-less pass (the chosen receiver's number unknown) goes where the individual layer chose."""
    out, _ = trained
    p = skill.Pass.load(out)
    rng = np.random.default_rng(2)
    arena = Arena(1, 3, 0, seed=2, noise=NoiseConfig())
    P.place(arena, [P.Situation((-10.0, 0.0, 0.0), [(-8.5, 0.8), (2.0, -8.0)], [])], rng)   # 1.7 m, 14.4 m
    P.warm_up(arena, 4)
    wm = arena.models[0][0]
    near = [t for t in skill.known(wm.teammates)
            if math.hypot(t.x - wm.me.x, t.y - wm.me.y) <= skill.RECEIVER_MIN_DIST]
    assert len(near) == 1 and len(skill.known(wm.teammates)) == 2
    (far,) = skill.candidates(wm)
    assert math.hypot(far.x - wm.me.x, far.y - wm.me.y) > 10.0
    _, far_dir = wm.relative(far.x, far.y)
    assert abs(p.act(wm, {}).body.direction - far_dir) < 20.0
    with pytest.raises(SkillError, match='not known'):
        p.act(wm, {'target': near[0].unum})


def test_features_mirror_form():
    arena, wm = _scene(n_mates=2, n_opps=2)
    mates = sorted(skill.known(wm.teammates), key=lambda t: t.unum)
    opps = skill.known(wm.opponents)
    for t in mates:
        for o in opps:
            x = skill.features(wm, t, o)
            d_t, a_t = wm.relative(t.x, t.y)
            d_o, a_o = wm.relative(o.x, o.y)
            assert x[1] >= 0 and x[0] == pytest.approx(d_t, abs=1e-4) and x[2] == pytest.approx(d_o, abs=1e-4)
            assert abs(x[3]) == pytest.approx(abs(((a_o - a_t) + 180) % 360 - 180), abs=1e-3)


def test_bad_weights_raise(tmp_path, trained):
    with pytest.raises(nets.WeightsError, match=str(tmp_path / 'pass.npz')):
        skill.Pass.load(tmp_path)
    (tmp_path / 'pass.npz').write_bytes(b'not a zip file')
    with pytest.raises(nets.WeightsError, match='pass.npz'):
        skill.load(tmp_path)


@pytest.mark.parametrize('outputs, output', [(3, 'linear'), (1, 'linear'), (2, 'sigmoid')])
def test_a_net_of_other_outputs_is_refused_at_load(tmp_path, outputs, output):
    """success() reads the net's one output as P(success): a file of the same inputs with other outputs (another
    model saved as pass.npz) is refused naming the file, not read as a 'probability' of 10."""
    shipped = nets.MLP.load(nets.default_path('pass'), 'pass')
    width = shipped.weights[-1].shape[0]
    nets.MLP(shipped.weights[:-1] + [np.ones((width, outputs), np.float32)],
             shipped.biases[:-1] + [np.zeros(outputs, np.float32)], shipped.mean, shipped.std, shipped.activation,
             output, dict(shipped.meta)).save(tmp_path / 'pass.npz')
    with pytest.raises(nets.WeightsError, match=re.escape(
            f'{tmp_path / "pass.npz"} has 4 inputs and {outputs} {output} outputs, expected 4 inputs and 1 sigmoid '
            f'outputs; re-create it with `il train pass`')):
        skill.Pass.load(tmp_path)


def test_evaluate_shape_and_determinism(trained):
    out, _ = trained
    a = P.evaluate(seed=7, episodes=12, weights_dir=out, intercept='analytic', batch=6)
    b = P.evaluate(seed=7, episodes=12, weights_dir=out, intercept='analytic', batch=6)
    assert a == b
    for k in ('net', 'random'):
        r = a[k]
        assert r['success'] + r['failure'] == 12
        assert r['interval'][0] <= r['rate'] <= r['interval'][1]
    assert a['paper'] == {'net': 0.839, 'random': 0.772}
