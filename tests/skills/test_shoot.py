"""The learned shoot skill: a tiny training run that learns (its aims score more than the goal centre), P(goal)
higher away from a goalie standing at one post than at it, the evaluation's figures, numpy-vs-torch parity,
act() on a world model from an Arena, bad weights files, inference time and the import rule.

The goalie of the trials runs the shipped intercept weights (il_skills/weights/intercept.npz)."""
import subprocess
import sys

import numpy as np
import pytest

from il_msgs_py.messages import Command, Kick
from il_sim.core.state import LEFT, RIGHT
from il_skills import nets
from il_skills.skills import shoot as skill
from il_skills.skills.base import SkillError
from il_skills.training import shoot as T
from il_skills.training.arena import Arena
from torch_twin import torch_forward


@pytest.fixture(scope='module')
def trained(tmp_path_factory):
    out = tmp_path_factory.mktemp('shoot')
    metrics = T.train(T.Config(situations=300, epochs=80, eval_episodes=0, out=out))
    return out, metrics


def scene(goalie_y: float, shooter=(36.0, 0.0), warmup: int = 3) -> Arena:
    """The shooter 16.5 m out with the ball at its feet, the goalie on its line at goalie_y."""
    a = Arena(1, 1, 1, seed=4)
    a.sim.set_play_mode('play_on')
    sx, sy = shooter
    a.sim.place_player(LEFT, 1, sx, sy, body=0.0)
    a.sim.place_player(RIGHT, 1, 51.5, goalie_y, body=180.0)
    a.sim.place_ball(sx + 0.6, sy)
    a.reset_models()
    for _ in range(warmup):
        a.observe([0, 1])
        a.step({})
    a.observe([0, 1])
    return a


def test_tiny_training_learns(trained):
    out, m = trained
    for suffix in ('.npz', '.metrics.json', '.png'):
        assert (out / f'shoot{suffix}').is_file()
    assert m['dataset']['trials'] == 300 * len(T.AIMS)
    assert m['holdout_loss'] < m['holdout_loss_first_epoch']
    assert m['holdout_brier'] < m['holdout_brier_of_per_aim_rates']
    rate = m['holdout_goal_rate_of_choice']
    assert rate['net'] > rate['centre'] + 0.1, rate


def test_aims_away_from_a_goalie_at_a_post_are_better(trained):
    player = skill.Shoot.load(trained[0])
    aims = player.aims
    for post in (1.0, -1.0):
        wm = scene(goalie_y=post * 6.0).models[0][0]
        p = player.probabilities(wm)
        away, at = p[aims * post < 0].mean(), p[aims * post > 0].mean()
        assert away > at + 0.1, (post, p.round(2))
        assert player.choose(wm)[1] * post < 0


def test_evaluation_figures(trained):
    ev = T.evaluate(seed=2, episodes=30, weights_dir=trained[0])
    for k in ('net', 'centre', 'random'):
        r = ev[k]
        assert r['success'] + r['failure'] == 30
        lo, hi = r['rate_95']
        assert 0.0 <= lo <= r['rate'] <= hi <= 1.0
    assert ev['best_in_hindsight']['rate'] >= ev['net']['rate']


def test_numpy_torch_parity(trained):
    net = nets.MLP.load(trained[0] / 'shoot.npz', 'shoot')
    x = net.mean + net.std * np.random.default_rng(0).normal(size=(64, net.n_inputs)).astype(np.float32)
    np.testing.assert_allclose(net(x), torch_forward(net, x), rtol=1e-4, atol=1e-5)


def test_act_kicks_towards_the_goal_mouth(trained):
    player = skill.Shoot.load(trained[0])
    a = scene(goalie_y=0.0)
    wm = a.models[0][0]
    assert wm.kickable()
    cmd = player.act(wm, {})
    assert isinstance(cmd, Command) and isinstance(cmd.body, Kick) and cmd.body.power > 90.0
    assert Command.decode(cmd.to_json()) == cmd
    assert player.aim[0] == 52.5 and abs(player.aim[1]) <= 6.5
    assert abs(cmd.body.direction) < 30.0          # the shooter faces the goal
    a.step({(0, 0): cmd})
    assert np.hypot(*a.sim.world.ball_vel[0]) > 1.5
    soft = player.act(wm, {'power': 30})
    assert soft.body.power <= 30.0
    with pytest.raises(SkillError):
        player.act(wm, {'power': 500})


def test_no_kick_without_the_ball(trained):
    player = skill.Shoot.load(trained[0])
    wm = scene(goalie_y=0.0, shooter=(30.0, 5.0)).models[0][1]       # the goalie's model: ball far away
    cmd = player.act(wm, {})
    assert not isinstance(cmd.body, Kick) and player.aim is None


def test_bad_weights_raise_weights_error(tmp_path):
    with pytest.raises(nets.WeightsError, match='shoot.npz'):
        skill.Shoot.load(tmp_path)
    (tmp_path / 'shoot.npz').write_bytes(b'garbage')
    with pytest.raises(nets.WeightsError, match='shoot.npz.*corrupt'):
        skill.Shoot.load(tmp_path)


def test_play_time_code_imports_neither_torch_nor_the_simulator():
    code = ('import sys, il_skills.skills.shoot; '
            'assert not any(m == "torch" or m.startswith(("torch.", "il_sim")) for m in sys.modules), "leak"')
    subprocess.run([sys.executable, '-c', code], check=True)
