"""The dribble skill (Q-TD): its discretisation, the stopping rule, a tiny training run that must beat a
random dribble direction, restarts that keep the best-validated run, act() from a world model in a small
arena, weights errors, inference time, and that the shipped table is what its training command makes now."""
import json
import math
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest

from il_msgs_py import paths
from il_msgs_py.messages import Command, Dash, Kick, Turn
from il_skills import nets
from il_skills.skills import dribble as skill
from il_skills.skills.base import SkillError
from il_skills.training import dribble as T


def test_state_space_and_bins():
    assert skill.N_STATES == 5 * 7 * 8 == 280
    seen = {skill.discretise(g, d, r) for g in (-50, -20, 0, 20, 50) for d in (1, 3, 5, 9, 13, 20, 30)
            for r in (-160, -110, -70, -35, 0, 35, 70, 110)}
    assert seen == set(range(skill.N_STATES))          # every bin reachable, no two collide
    assert skill.discretise(0.0, 5.0, 170.0) == skill.discretise(0.0, 5.0, -170.0)   # "behind" is one bin
    # no opponent known: the farthest distance bin, direction "ahead"
    assert skill.discretise(0.0, math.inf, 0.0) == skill.discretise(0.0, 30.0, 0.0)
    assert skill.discretise(0.0, math.inf, 0.0) == (2 * skill.N_DIST + skill.N_DIST - 1) * skill.N_DIR + 4


def test_stopping_rule():
    cfg = T.Config(window=5, min_epochs=10, min_threshold=2.0, max_tol=0.5)
    rising = [float(e) for e in range(40)]
    assert T.stopping_epoch([3.0] * 40, rising, cfg) is None                 # the max keeps rising
    flat = [10.0] * 40
    assert T.stopping_epoch([1.0] * 40, flat, cfg) is None                   # the min stays below
    e = T.stopping_epoch([3.0] * 40, flat, cfg)
    assert e is not None and 10 <= e <= 15


@pytest.fixture(scope='module')
def trained(tmp_path_factory):
    out = tmp_path_factory.mktemp('dribble')
    t0 = time.time()
    metrics = T.train(T.Config(seed=0, out=out, max_epochs=80, restarts=1, validation_episodes=8, eval_episodes=0))
    return out, metrics, time.time() - t0


def test_tiny_training_beats_random(trained):
    out, metrics, seconds = trained
    assert (out / 'dribble.npz').is_file() and (out / 'dribble.png').is_file()
    assert (out / 'dribble.metrics.json').is_file()
    assert metrics['epochs'] == 80 and len(metrics['per_epoch']['min']) == 80
    assert metrics['qtable']['states'] == skill.N_STATES
    table = nets.QTable.load(out / 'dribble.npz', 'dribble')
    assert table.q.shape == (skill.N_STATES, 5) and table.meta['action_directions'] == list(skill.ACTIONS)
    result = T.evaluate(seed=11, episodes=48, weights_dir=out)
    print(seconds, result)
    assert set(result) >= {'learned', 'straight', 'random', 'epochs_to_stop'}
    for k in ('learned', 'straight', 'random'):
        assert set(result[k]) >= {'min', 'mean', 'max', 'kept_rate'}
    assert result['learned']['mean'] > result['random']['mean'] + 1.0
    assert T.evaluate(seed=11, episodes=48, weights_dir=out) == result     # same seed, same result


def test_restarts_keep_the_run_that_validates_best_and_each_run_is_the_single_run_of_its_seed(tmp_path):
    cfg = dict(max_epochs=12, validation_episodes=24, eval_episodes=0)
    metrics = T.train(T.Config(seed=5, out=tmp_path / 'both', restarts=3, **cfg))
    runs = metrics['restarts']
    assert [r['seed'] for r in runs] == [5, 6, 7] and all(r['epochs'] == 12 for r in runs)
    gains = [r['validation']['mean'] for r in runs]
    assert len(set(gains)) > 1, 'the seeds should make tables that dribble differently'
    kept = metrics['kept_run']
    assert gains[kept['run'] - 1] == max(gains) and kept['seed'] == runs[kept['run'] - 1]['seed']
    saved = nets.QTable.load(tmp_path / 'both' / 'dribble.npz', 'dribble')
    assert saved.meta['run_seed'] == kept['seed']
    for r in runs:        # every run is the training of its seed alone: the kept table can be made again
        alone = T.train(T.Config(seed=r['seed'], out=tmp_path / str(r['seed']), restarts=1, **cfg))
        assert alone['restarts'][0]['epochs'] == r['epochs'] and alone['kept_run']['seed'] == r['seed']
        table = nets.QTable.load(tmp_path / str(r['seed']) / 'dribble.npz', 'dribble')
        assert np.array_equal(table.q, saved.q) == (r['seed'] == kept['seed'])


def test_seed_plus_restarts_must_fit_a_seed():
    with pytest.raises(ValueError, match='seed \\+ restarts - 1 must be at most'):
        T.Config(seed=2 ** 63 - 1, restarts=2)
    assert T.Config(seed=2 ** 63 - 1, restarts=1).restarts == 1


def _game(opp_dist=12.0):
    game = T.Dribbling(1, 3, T.Config(), T.learned_intercept()[0], lambda b, s, wm: 2)
    game.reset(0, (-20.0, 0.0, 0.0, -20.0 + opp_dist, 2.0, 180.0))
    a = game.arena
    for _ in range(3):
        a.observe([T.D, T.O])
        a.step({})
    a.observe([T.D, T.O])
    return game, a.models[0][T.D]


def test_a_table_trained_without_evaluation_is_evaluated_on_the_default_number_of_situations(trained, monkeypatch):
    """il eval dribble on a table made with --eval-episodes 0 (as the shipped-table test makes one): the
    default number of situations, not none (which crashed)."""
    monkeypatch.setattr(T.Config, 'eval_episodes', 6)       # the default, made small for the test
    assert T.evaluate(seed=3, weights_dir=trained[0])['episodes'] == 6


def test_act_from_world_model(trained):
    out, _, _ = trained
    dribble = skill.load(out)
    game, wm = _game()
    assert skill.controlled(wm)
    cmd = dribble.act(wm, {})
    assert isinstance(cmd, Command) and isinstance(cmd.body, Kick) and cmd.cycle == wm.cycle
    s = skill.state(wm)
    assert skill.opponent(wm) is not None
    g, d, r = skill.features(wm)
    assert abs(d - 12.0) < 1.5 and abs(r - math.degrees(math.atan2(2.0, 12.0))) < 8.0 and abs(g) < 2.0
    assert cmd.body == skill.kick(wm, dribble.table.best(s)).body
    # ball away from the feet: the skill chases it
    game.arena.sim.place_ball(-16.0, 3.0)
    for _ in range(2):
        game.arena.observe([T.D])
        game.arena.step({})
    game.arena.observe([T.D])
    wm = game.arena.models[0][T.D]
    cmd = dribble.act(wm, {})
    assert isinstance(cmd.body, (Dash, Turn))
    with pytest.raises(SkillError):
        dribble.act(wm, None)


def test_remembered_opponent():
    """With no opponent tracked, the state uses wm.last_opponent."""
    game, wm = _game()

    class Forgetful:
        def __init__(self, wm):
            self._wm = wm

        def __getattr__(self, k):
            return getattr(self._wm, k)

        @property
        def opponents(self):
            return []

    f = Forgetful(wm)
    assert wm.last_opponent is not None
    assert skill.state(f) == skill.state(wm)


def test_weights_errors(tmp_path, trained):
    with pytest.raises(nets.WeightsError, match='dribble.npz'):
        skill.load(tmp_path)
    (tmp_path / 'dribble.npz').write_bytes(b'not a zip file')
    with pytest.raises(nets.WeightsError, match='dribble.npz'):
        skill.load(tmp_path)
    # a Q-table of the wrong shape
    nets.QTable(q=np.zeros((3, 5), np.float32), visits=np.zeros((3, 5), np.int64),
                meta={}).save(tmp_path / 'dribble.npz')
    with pytest.raises(nets.WeightsError, match='dribble'):
        skill.load(tmp_path)


def test_the_opponent_runs_the_lower_dir_intercept_when_it_is_there_else_the_shipped_one(tmp_path):
    shipped = nets.default_path('intercept')
    _, desc = T.learned_intercept(tmp_path)              # no intercept weights there: the shipped ones
    assert desc == f'learned intercept, {paths.fingerprint(shipped)}'
    mine = tmp_path / 'intercept.npz'
    shutil.copyfile(shipped, mine)
    opp, desc = T.learned_intercept(tmp_path)
    assert desc == f'learned intercept, {paths.fingerprint(mine)}' and opp.name == 'intercept'
    mine.write_bytes(b'not a weights file')             # corrupt: an error naming it, never a stand-in
    with pytest.raises(nets.WeightsError, match='intercept.npz'):
        T.learned_intercept(tmp_path)


@pytest.mark.slow
def test_the_shipped_table_is_what_il_train_dribble_makes_from_this_code(tmp_path):
    """The shipped table is the README's command run on the code of now: its recorded config is the defaults,
    and the command (in its own process, so that il pins numpy's kernels as in every match) makes the same
    table. A change of the simulator core, the world model or the intercept net that changes what the
    training sees fails here: retrain the layers bottom-up (README, "Training, bottom-up")."""
    shipped = nets.QTable.load(nets.WEIGHTS_DIR / 'dribble.npz', 'dribble')
    assert shipped.meta['config'] == T.config_json(T.Config()), 'the shipped table was trained with other flags'
    # the kept run alone (run r of a training is the run of seed + r: test_restarts_...), which the shipped
    # metrics say the validation chose
    kept = json.loads((nets.WEIGHTS_DIR / 'dribble.metrics.json').read_text())['kept_run']
    assert shipped.meta['run_seed'] == kept['seed']
    # one run validates nothing against another, and the validation plays a stream of its own: one episode
    out = subprocess.run([sys.executable, '-m', 'il_cli.main', 'train', 'dribble', '--out', str(tmp_path),
                          '--seed', str(kept['seed']), '--restarts', '1', '--eval-episodes', '0',
                          '--validation-episodes', '1'],
                         capture_output=True, text=True, timeout=240)
    assert out.returncode == 0, out.stderr[-2000:]
    made = nets.QTable.load(tmp_path / 'dribble.npz', 'dribble')
    changed = int((made.q != shipped.q).sum())
    assert changed == 0 and np.array_equal(made.visits, shipped.visits), (
        f'il train dribble now makes another table ({changed} of {made.q.size} Q-values differ): the shipped '
        'weights are stale; retrain them bottom-up')
