"""Training runs bottom-up: every training that runs a frozen lower layer reads it from --lower-dir (an earlier
training's --out) where that folder holds its file, else from the shipped weights, and records which file
(path and sha256) it ran. So a whole stack retrained into one folder trains and evaluates on itself."""
import dataclasses
import importlib
import shutil

import numpy as np
import pytest
from weights_folders import lame_intercept, shipped_stack

from il_cli.main import CliError, build_parser
from il_cli.tournament import matches
from il_cli.train import TRAINERS
from il_individual.training import dribble_pass as dp_training
from il_individual.training.play import TeamSpec, choice_file, make_individual
from il_msgs_py import paths
from il_skills import nets
from il_skills.skills import LEARNED, registry
from il_skills.training import dribble as dribble_training
from il_skills.training.common import ConfigError
from il_team.training import captain as captain_training

CONFIGS = {name: importlib.import_module(module).Config for name, module in TRAINERS.items()}
WITHOUT_LOWER_LAYERS = {'intercept', 'anticipate'}      # trained against analytic players only


@pytest.mark.parametrize('name', sorted(CONFIGS))
def test_every_training_above_the_bottom_takes_lower_dir_and_refuses_a_folder_that_is_not_there(name, tmp_path):
    cls = CONFIGS[name]
    fields = {f.name for f in dataclasses.fields(cls)}
    if name in WITHOUT_LOWER_LAYERS:
        assert 'lower_dir' not in fields
        return
    assert cls().lower_dir == ''                          # the default: the shipped layers
    assert cls(lower_dir=str(tmp_path)).lower_dir == str(tmp_path)
    with pytest.raises(ConfigError, match=r'lower_dir \(--lower-dir\): no such folder: .*nowhere'):
        cls(lower_dir=str(tmp_path / 'nowhere'))


def test_the_dribble_opponent_is_the_lower_dir_intercept_in_training_and_evaluation(tmp_path):
    lower, out = tmp_path / 'lower', tmp_path / 'out'
    lower.mkdir()
    lame = lame_intercept(lower)
    metrics = dribble_training.train(dribble_training.Config(seed=0, out=out, max_epochs=12, eval_episodes=0,
                                                             restarts=1, validation_episodes=8, lower_dir=str(lower)))
    assert metrics['opponent'] == f'learned intercept, {paths.fingerprint(lame)}'
    table = nets.QTable.load(out / 'dribble.npz', 'dribble')
    assert table.meta['opponent'] == metrics['opponent']
    # the evaluation of the same table on the same situations, against either opponent
    against_lame = dribble_training.evaluate(seed=3, episodes=16, weights_dir=out, lower_dir=str(lower))
    against_shipped = dribble_training.evaluate(seed=3, episodes=16, weights_dir=out, lower_dir='')
    assert against_lame['opponent'] == metrics['opponent']
    assert against_shipped['opponent'] == f'learned intercept, {paths.fingerprint(nets.default_path("intercept"))}'
    # an opponent that no longer intercepts lets a dribble straight at the goal keep the ball more often
    assert against_lame['straight']['kept_rate'] > against_shipped['straight']['kept_rate']
    # --weights-dir alone: the lower layers come from the same folder where it holds them (out holds none)
    assert dribble_training.evaluate(seed=3, episodes=16, weights_dir=out) == against_shipped


def test_the_skills_registry_can_fill_a_partial_folder_from_the_shipped_weights(tmp_path):
    lame = lame_intercept(tmp_path)
    with pytest.raises(nets.WeightsError, match='shoot.npz'):       # a node's folder holds every skill
        registry(tmp_path)
    skills = registry(tmp_path, shipped_fallback=True)
    assert set(LEARNED) <= set(skills)
    assert skills['intercept'].net.path == lame
    assert skills['dribble'].table.path == nets.default_path('dribble')


def test_a_team_plays_the_lower_dir_layers_and_the_captain_records_each_file(tmp_path):
    lame = lame_intercept(tmp_path)
    shutil.copyfile(choice_file(), tmp_path / 'dribble_pass.npz')
    individual = make_individual(TeamSpec('learned', lower_dir=str(tmp_path)), 'left')
    assert individual.skills['intercept'].net.path == lame
    assert individual.choice.net.path == tmp_path / 'dribble_pass.npz'
    assert make_individual(TeamSpec('learned'), 'left').choice.net.path == choice_file()
    layers = captain_training.lower_layers(str(tmp_path))
    assert layers['intercept'] == paths.fingerprint(lame)
    assert layers['dribble_pass'] == paths.fingerprint(tmp_path / 'dribble_pass.npz')
    assert layers['pass'] == paths.fingerprint(nets.default_path('pass'))
    assert set(layers) == set(LEARNED) | {'dribble_pass'}


def test_the_dribble_pass_play_outs_file_is_reused_only_for_the_same_skills(tmp_path):
    cfg = dp_training.Config(configurations=4, batch=4, repeats=1, horizon=5, data=str(tmp_path / 'p.npz'))
    skills = dp_training.load_skills()
    first = dp_training.play_outs(cfg, np.random.default_rng(0), skills)
    assert 'reused' not in first
    assert dp_training.play_outs(cfg, np.random.default_rng(0), skills)['reused'].endswith('p.npz')
    lower = tmp_path / 'lower'
    lower.mkdir()
    lame_intercept(lower)                   # another intercept skill: the saved play-outs are not its
    other = dataclasses.replace(cfg, lower_dir=str(lower))
    assert 'reused' not in dp_training.play_outs(other, np.random.default_rng(0), dp_training.load_skills(lower))


def test_a_tournament_gives_a_weights_folder_to_every_match_of_its_side_and_checks_it_first(tmp_path):
    stack = shipped_stack(tmp_path / 'stack')

    def jobs(pairings):
        return matches(build_parser().parse_args(['tournament', '--pairings', pairings, '--matches', '2',
                                                  '--left-weights', str(stack), '--out', str(tmp_path / 't')]))

    played = jobs('learned:random,scripted:learned')
    assert len(played) == 4
    for job in played:
        i = job['argv'].index('--left-weights')
        assert job['argv'][i + 1] == str(stack.resolve()) and '--right-weights' not in job['argv']
        assert (job['left_weights'], job['right_weights']) == (str(stack), None)     # for the table
    (stack / 'captain.npz').unlink()
    with pytest.raises(CliError, match='--left-weights: .*stack lacks captain.npz'):
        jobs('learned:random,scripted:learned')         # the learned left team plays the table
    assert len(jobs('scripted:learned')) == 2          # the scripted one does not
