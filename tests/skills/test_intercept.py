"""The learned intercept skill: a tiny training run that learns, the net's success beating the naive chase on
a fixed small set, numpy-vs-torch parity, act() on world models from an Arena, the kickable flag, bad
weights files, inference time, determinism and the import rule of play-time code."""
import subprocess
import sys

import numpy as np
import pytest

from il_msgs_py.messages import Command, Dash, Turn
from il_msgs_py.server_params import ServerParams
from il_skills import nets
from il_skills.skills import intercept as skill
from il_skills.skills.base import SkillError
from il_skills.training import intercept as T
from torch_twin import torch_forward


@pytest.fixture(scope='module')
def trained(tmp_path_factory):
    out = tmp_path_factory.mktemp('intercept')
    metrics = T.train(T.Config(situations=1500, epochs=25, eval_episodes=0, out=out))
    return out, metrics


@pytest.fixture(scope='module')
def arena():
    sit = T.sample_situations(np.random.default_rng(11), 6, ServerParams())
    return T.make_arena(sit, 0, 6, seed=5, warmup=3)


def test_tiny_training_learns(trained):
    out, m = trained
    for suffix in ('.npz', '.metrics.json', '.png'):
        assert (out / f'intercept{suffix}').is_file()
    assert m['dataset']['samples'] > 1000
    assert m['holdout_loss'] < m['holdout_loss_first_epoch']
    regret = m['holdout_regret_cycles']
    assert regret['net'] < 0.5 * regret['chase'], regret


def test_net_beats_naive_on_a_fixed_set(trained):
    out, _ = trained
    ev = T.evaluate(seed=3, episodes=120, weights_dir=out, horizon=25)
    assert ev['net']['success'] + ev['net']['failure'] == 120
    assert ev['net']['rate'] > ev['naive']['rate'] + 0.05, ev
    assert ev['net']['mean_cycles_common'] < ev['naive']['mean_cycles_common']


def test_numpy_torch_parity(trained):
    net = nets.MLP.load(trained[0] / 'intercept.npz', 'intercept')
    x = net.mean + net.std * np.random.default_rng(0).normal(size=(64, net.n_inputs)).astype(np.float32)
    np.testing.assert_allclose(net(x), torch_forward(net, x), rtol=1e-4, atol=1e-5)


def test_act_returns_valid_commands(trained, arena):
    player = skill.Intercept.load(trained[0])
    for b in range(arena.batch):
        wm = arena.models[b][T.PLAYER]
        cmd = player.act(wm, {})
        assert isinstance(cmd, Command) and cmd.cycle == wm.cycle
        assert cmd.body is None or isinstance(cmd.body, (Dash, Turn))
        assert Command.decode(cmd.to_json()) == cmd
        x, y, t = player.target(wm)
        assert np.isfinite([x, y, t]).all() and 0 <= t <= 50
    with pytest.raises(SkillError):
        player.act(arena.models[0][T.PLAYER], {'power': 'full'})


def test_kickable_ball_gives_no_body_and_the_flag(trained):
    sit = {k: np.array([v]) for k, v in dict(px=0.0, py=0.0, body=0.0, power=0.0, bx=0.7, by=0.0,
                                              bvx=0.0, bvy=0.0).items()}
    a = T.make_arena(sit, 0, 1, seed=1, warmup=2)
    wm = a.models[0][T.PLAYER]
    assert wm.kickable()
    player = skill.Intercept.load(trained[0])
    cmd = player.act(wm, {})
    assert cmd.body is None and player.reached


def test_plays_out_to_the_ball(trained, arena):
    """Closed loop from one frozen situation per world: the ball is reached on most of them."""
    import copy
    players = {}
    times = T.play_out(copy.deepcopy(arena), lambda b, wm: players.setdefault(
        b, skill.Intercept.load(trained[0])).act(wm, {}), 50)
    assert np.isfinite(times).sum() >= arena.batch - 1


def test_bad_weights_raise_weights_error(tmp_path):
    with pytest.raises(nets.WeightsError, match='intercept.npz'):
        skill.Intercept.load(tmp_path)
    (tmp_path / 'intercept.npz').write_bytes(b'not a zip file')
    with pytest.raises(nets.WeightsError, match='intercept.npz.*corrupt'):
        skill.Intercept.load(tmp_path)


def test_same_seed_same_data():
    cfg = T.Config(situations=40, chunk=20)
    a, b = T.generate(cfg, 40, 7, 'a'), T.generate(cfg, 40, 7, 'b')
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])


def test_play_time_code_imports_neither_torch_nor_the_simulator():
    code = ('import sys, il_skills.skills.intercept; '
            'assert not any(m == "torch" or m.startswith(("torch.", "il_sim")) for m in sys.modules), "leak"')
    subprocess.run([sys.executable, '-c', code], check=True)
