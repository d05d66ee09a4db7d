"""The learned dribble-or-pass choice: its features, labels played out on copied states (and their
determinism), the statistical tie rule, a tiny training run that learns (beats the random choice and the
majority label), the net at play time, its weights file."""
import math
import re

import numpy as np
import pytest
from fake_world import FakeWorld, Me, Thing

from il_individual import dribble_pass as dp
from il_skills import nets
from il_skills import viewcone
from il_skills.skills import dribble

SKILLS = ('intercept', 'pass', 'dribble', 'anticipate')


def _shipped_skills():
    """The layer below is shipped: a missing weights file fails here, by name, rather than deep in a test."""
    missing = [s for s in SKILLS if not nets.default_path(s).is_file()]
    assert not missing, f'basic-skill weights missing: {missing} (README, "Training, bottom-up")'


@pytest.fixture(scope='module')
def training(tmp_path_factory):
    """A tiny-budget training run on a fixed seed into a temporary folder (pytest's: it keeps the last few)."""
    _shipped_skills()
    from il_individual.training import dribble_pass as tr
    out = tmp_path_factory.mktemp('dribble_pass')
    cfg = tr.Config(seed=3, out=out, configurations=120, batch=60, horizon=25, repeats=2, tie_z=1.0,
                    epochs=80, hidden=8, eval_episodes=0)
    metrics = tr.train(cfg)
    return tr, cfg, metrics


def small(**kw):
    from il_individual.training import dribble_pass as tr
    base = dict(seed=0, batch=4, horizon=12, repeats=1, warmup=4)
    base.update(kw)
    return tr.Config(**base)


# -- features ------------------------------------------------------------------------------------------

def dribble_stepping(action_deg: float) -> dribble.Dribble:
    """A dribble skill whose Q-table picks the step action_deg off the goal direction in every state."""
    q = np.zeros((dribble.N_STATES, len(dribble.ACTIONS)), np.float32)
    q[:, dribble.ACTIONS.index(action_deg)] = 1.0
    return dribble.Dribble(nets.QTable(q, np.zeros_like(q, dtype=np.int64), {}))


STRAIGHT = dribble_stepping(0.0)      # steps straight at the goal centre



def test_features_are_the_learners_own_viewcone_and_the_goal_direction():
    wm = FakeWorld(me=Me(x=0.0, y=0.0, body=0.0), ball=Thing(0.5, 0.0),
                   teammates=[Thing(10.0, 1.0, unum=7), Thing(-10.0, 0.0, unum=8)],
                   opponents=[Thing(10.0, 10.0 * math.tan(math.radians(20.0)), unum=4),
                              Thing(8.0, -8.0 * math.tan(math.radians(40.0)), unum=5, conf=0.1)])
    x = dp.features(wm, STRAIGHT)
    assert x.shape == (len(dp.FEATURES),) and x.dtype == np.float32
    arcs = x[:viewcone.N_ARCS]
    # teammate at +5.7 deg: arc 3; opponent at +20 deg: arc 4; the one behind and the unsure opponent don't count
    assert list(arcs) == [0, 0, 0, viewcone.TEAMMATE, viewcone.OPPONENT, 0]
    # the goal is straight ahead of the body: sin 0, cos 1
    assert x[6] == pytest.approx(0.0, abs=1e-6) and x[7] == pytest.approx(1.0)
    # turned to face up the left touchline, the goal is 90 degrees to the right of the body: the mirror form
    # (arcs reversed, direction negated) sees it 90 degrees to the left
    wm.me = Me(x=0.0, y=0.0, body=90.0)
    x = dp.features(wm, STRAIGHT)
    assert x[6] == pytest.approx(1.0) and x[7] == pytest.approx(0.0, abs=1e-6)


def test_added_features_come_from_the_learners_own_model():
    wm = FakeWorld(me=Me(x=0.0, y=0.0, body=0.0), ball=Thing(0.5, 0.0),
                   teammates=[Thing(10.0, 3.0, unum=7)],
                   opponents=[Thing(4.0, 4.0, unum=4), Thing(13.0, 3.0, unum=5), Thing(-3.0, 0.0, unum=6, conf=0.1)])
    f = dict(zip(dp.FEATURES, dp.features(wm, STRAIGHT, 0.8, wm.teammates[0])))
    assert len(dp.FEATURES) == 19 and dp.FEATURES[:8] == dp.PAPER_FEATURES
    assert f['pass_success'] == pytest.approx(0.8)
    assert f['rec_adv'] == pytest.approx(10.0) and f['rec_side'] == pytest.approx(3.0)
    assert f['rec_opp'] == pytest.approx(3.0)                      # the opponent 3 m behind the receiver
    # the closest known opponent: 45 degrees left of the goal direction (the unsure one behind doesn't count)
    assert f['opp_dist'] == pytest.approx(math.hypot(4, 4), rel=1e-5)
    assert f['opp_sin'] == pytest.approx(math.sqrt(0.5), rel=1e-4)
    assert f['opp_cos'] == pytest.approx(math.sqrt(0.5), rel=1e-4)
    assert f['ahead_dist'] == pytest.approx(math.hypot(4, 4), rel=1e-5)
    assert f['goal_dist'] == dp.FAR                                # 52.5 m away: capped
    wm.me = Me(x=30.0, y=0.0, body=0.0)
    assert dict(zip(dp.FEATURES, dp.features(wm, STRAIGHT)))['goal_dist'] == pytest.approx(22.5)
    # no receiver (no pass possible) and nobody known: the defaults
    empty = dict(zip(dp.FEATURES, dp.features(FakeWorld(me=Me(), ball=Thing(0.5, 0.0)), STRAIGHT)))
    assert empty['rec_adv'] == 0.0 and empty['rec_opp'] == dp.FAR and empty['opp_dist'] == dp.FAR


def test_a_situation_and_its_mirror_image_have_the_same_features():
    rng = np.random.default_rng(4)
    for _ in range(20):
        me = Me(x=rng.uniform(-40, 40), y=rng.uniform(-25, 25), body=rng.uniform(-180, 180))
        mates = [Thing(me.x + rng.uniform(-20, 20), me.y + rng.uniform(-20, 20), unum=k) for k in range(2, 6)]
        opps = [Thing(me.x + rng.uniform(-20, 20), me.y + rng.uniform(-20, 20), unum=k) for k in range(1, 5)]
        wm = FakeWorld(me=me, ball=Thing(me.x, me.y), teammates=mates, opponents=opps)
        flip = lambda t: Thing(t.x, -t.y, unum=t.unum)  # noqa: E731
        mirrored = FakeWorld(me=Me(x=me.x, y=-me.y, body=-me.body), ball=flip(wm.ball),
                             teammates=[flip(t) for t in mates], opponents=[flip(t) for t in opps])
        np.testing.assert_allclose(dp.features(wm, STRAIGHT, 0.6, mates[0]),
                                   dp.features(mirrored, STRAIGHT, 0.6, flip(mates[0])), atol=1e-4)
        assert dp.features(wm, STRAIGHT)[6] >= 0.0


def test_the_dribble_features_are_where_the_dribble_skill_would_step():
    # from (30, 20) the goal centre lies 32 degrees right of straight up the field (team frame -32)
    wm = FakeWorld(me=Me(x=30.0, y=20.0, body=0.0), ball=Thing(30.5, 20.0), opponents=[Thing(35.0, 15.0, unum=2)])
    goal = math.degrees(math.atan2(-20.0, 22.5))
    for action in dribble.ACTIONS:
        f = dict(zip(dp.FEATURES, dp.features(wm, dribble_stepping(action))))
        # the goal is to the right of the body: the mirror form negates sideways quantities
        assert f['drib_cos'] == pytest.approx(math.cos(math.radians(goal + action)), abs=1e-5)
        assert f['drib_sin'] == pytest.approx(-math.sin(math.radians(goal + action)), abs=1e-5)
    # stepping 90 degrees left of the goal direction from there goes mostly up the field; 90 right, back
    up = dict(zip(dp.FEATURES, dp.features(wm, dribble_stepping(90.0))))['drib_cos']
    back = dict(zip(dp.FEATURES, dp.features(wm, dribble_stepping(-90.0))))['drib_cos']
    assert up > 0.5 and back < -0.5
    # the shipped skill's own choice is what the shipped choice reads
    skill = dribble.load()
    f = dict(zip(dp.FEATURES, dp.features(wm, skill)))
    assert f['drib_cos'] == pytest.approx(math.cos(math.radians(skill.next_heading(wm))), abs=1e-5)


def test_closest_player_in_an_arc_decides_its_weight():
    wm = FakeWorld(me=Me(body=0.0), ball=Thing(0.5, 0.0), teammates=[Thing(20.0, -1.0, unum=7)],
                   opponents=[Thing(8.0, -0.5, unum=3)])
    assert dp.features(wm, STRAIGHT)[2] == viewcone.OPPONENT   # the opponent in front of the teammate hides it


# -- labels on copied states ---------------------------------------------------------------------------

def test_labels_from_copies_equal_replays_from_scratch():
    """Same seed, same decision: a play-out from a copy and one re-run from scratch score identically."""
    _shipped_skills()
    from il_individual.training import dribble_pass as tr
    cfg = small()
    skills = tr.load_skills()
    first = tr.label_batch(cfg, np.random.default_rng(11), cfg.batch, skills)
    again = tr.label_batch(cfg, np.random.default_rng(11), cfg.batch, skills)
    assert len(first['x']) > 0
    np.testing.assert_array_equal(first['gain'], again['gain'])
    np.testing.assert_array_equal(first['cycles'], again['cycles'])
    np.testing.assert_array_equal(first['x'], again['x'])
    # from scratch: the same placements and warm-up, then each decision played on the original state (no copy)
    for decision in (tr.DRIBBLE, tr.PASS):
        arena, _, feats, receivers = tr.prepare(cfg, np.random.default_rng(11), cfg.batch, skills)
        keep = receivers >= 0
        gain, cycles, _ = tr.play_out(arena, tr.decisions_for(decision, receivers), receivers, skills,
                                      cfg.horizon, cfg.support)
        np.testing.assert_array_equal(gain[keep], first['gain'][:, 0, decision])
        np.testing.assert_array_equal(cycles[keep], first['cycles'][:, 0, decision])
        np.testing.assert_array_equal(feats[keep], first['x'])


def test_the_two_decisions_really_differ_and_rewards_follow_the_formula():
    _shipped_skills()
    from il_individual.training import dribble_pass as tr
    cfg = small(batch=6, horizon=20)
    data = tr.label_batch(cfg, np.random.default_rng(5), cfg.batch, tr.load_skills())
    L = tr.label_stats(data, cfg.time_cost, 0.0)
    assert np.any(data['gain'][:, 0, 0] != data['gain'][:, 0, 1])
    np.testing.assert_allclose(L['reward'], data['gain'][:, 0] - 0.01 * data['cycles'][:, 0])
    assert set(np.unique(data['end'])) <= {'lost', 'out', 'limit'}
    assert (data['cycles'] >= 1).all() and (data['cycles'] <= cfg.horizon).all()


def test_statistical_tie_rule_drops_only_configurations_within_their_standard_errors():
    from il_individual.training import dribble_pass as tr
    # 3 configurations x 4 repeats; reward = gain (no cycles): pass - dribble = 5 (clear), 0.5 (within the SEs),
    # -4 (clear, dribble better)
    drib = np.array([[10, 11, 9, 10], [10, 12, 8, 10], [10, 10, 10, 10]], float)
    pas = np.array([[15, 16, 14, 15], [9, 13, 11, 9], [6, 7, 5, 6]], float)
    data = {'gain': np.stack([drib, pas], axis=-1), 'cycles': np.zeros((3, 4, 2), int)}
    L = tr.label_stats(data, 0.01, tie_z=1.0)
    se = L['se']
    np.testing.assert_allclose(se[1], [np.std([10, 12, 8, 10], ddof=1) / 2, np.std([9, 13, 11, 9], ddof=1) / 2])
    assert list(L['keep']) == [True, False, True] and list(L['y'][L['keep']]) == [1.0, 0.0]
    assert list(tr.label_stats(data, 0.01, tie_z=0.0)['keep']) == [True, True, True]
    assert list(tr.label_stats(data, 0.01, tie_margin=4.5)['keep']) == [True, False, False]
    agree = tr.split_half_agreement(L['reward_each'], L['keep'])
    assert agree == 1.0


def test_a_configuration_placed_again_is_placed_the_same_with_fresh_hidden_noise():
    """What the learner can see is the situation's; the others' faces and the view phases are drawn again."""
    _shipped_skills()
    from il_individual.training import dribble_pass as tr
    cfg = small(batch=3)
    skills = tr.load_skills()
    first, sits, _, _ = tr.prepare(cfg, np.random.default_rng(4), 3, skills)
    again, _, _, _ = tr.prepare(cfg, np.random.default_rng(5), 3, skills, situations=sits)
    assert all(s.ball_angle is not None for s in sits)
    fresh, _, _, _ = tr.prepare(cfg, np.random.default_rng(5), 3, skills)
    w1, w2 = first.sim.world, again.sim.world
    # the warm-up only turns players (they hold), so the positions are still the placement's
    np.testing.assert_allclose(w1.pos, w2.pos, atol=1e-5)
    np.testing.assert_allclose(w1.ball_pos, w2.ball_pos, atol=1e-5)
    assert not np.allclose(w1.pos, fresh.sim.world.pos)


def test_relabel_agreement_and_the_error_floor_it_implies():
    from il_individual.training import dribble_pass as tr
    sits = [tr.Situation((0.0, 0.0, 0.0), [], []) for _ in range(4)]
    cfg = small(tie_z=0.0)

    def labelled(margins, order):
        # one repeat; reward = gain: pass - dribble = margin
        gain = np.stack([np.zeros(len(margins)), np.array(margins, float)], axis=-1)[:, None, :]
        return {'gain': gain, 'cycles': np.zeros_like(gain, int), 'situations': [sits[i] for i in order]}
    first = labelled([1, 1, -1, 2], [0, 1, 2, 3])
    # placed again: situation 3 skipped, the others in another order; situation 1's label flips
    again = labelled([-1, -1, 1], [2, 1, 0])
    r = tr.relabel_agreement(first, again, cfg, choice=np.array([1, 0, 0, 0]))
    assert r['compared'] == 3 and r['agreement'] == pytest.approx(2 / 3, abs=1e-4)
    q = r['error_floor']
    assert 1 - 2 * q * (1 - q) == pytest.approx(2 / 3, abs=1e-3)
    assert r['choice_error'] == pytest.approx(1 / 3, abs=1e-4)      # situation 1 (of 0, 1, 2) chosen wrong
    assert tr.relabel_agreement(first, first, cfg)['error_floor'] == 0.0
    # a tie the second time: out of `compared`, but its margin's sign still counts for the upper estimate
    cfg = small(tie_z=0.0, tie_margin=0.5)
    again = labelled([-1, 0.2, 1], [2, 1, 0])
    r = tr.relabel_agreement(first, again, cfg)
    assert r['compared'] == 2 and r['agreement'] == 1.0 and r['error_floor'] == 0.0 and r['choice_error'] is None
    assert r['kept_first'] == 3 and r['agreement_kept_first'] == 1.0
    again = labelled([-1, -0.2, 1], [2, 1, 0])
    r = tr.relabel_agreement(first, again, cfg)
    assert r['compared'] == 2 and r['agreement'] == 1.0
    assert r['kept_first'] == 3 and r['agreement_kept_first'] == pytest.approx(2 / 3, abs=1e-4)
    assert r['error_floor_upper'] == q


def test_label_clarity_bins_the_error_by_how_clearly_the_play_outs_tell_the_better_decision():
    from il_individual.training import dribble_pass as tr
    # two repeats; reward = gain; pass - dribble margins 1, 5, 30, -0.5 with the standard errors they get
    gain = np.array([[[0, 0], [0, 2]], [[0, 4], [0, 6]], [[0, 30], [0, 30]], [[1, 0], [0, 0]]], float)
    L = tr.label_stats({'gain': gain, 'cycles': np.zeros_like(gain, int)}, time_cost=0.0)
    z = tr.clarity(L)
    # SE of a pair (a, b) is |a - b| / 2: margin 1 over SE 1, 5 over 1, 30 over 0 (inf), 0.5 over 0.5
    np.testing.assert_allclose(z, [1.0, 5.0, np.inf, 1.0])
    wrong = np.array([True, False, False, True])
    bins = tr.by_label_clarity(z, wrong)
    assert bins == {'1-2': {'n': 2, 'error': 1.0}, '5+': {'n': 2, 'error': 0.0}}
    # half the configurations wrong, but only the two close calls: 1.5 m given away of the 36.5 at stake
    assert tr.margin_weighted_error(L['margin'], wrong) == round(1.5 / 36.5, 4)
    assert tr.margin_weighted_error(np.zeros(2), np.array([True, False])) is None


# -- a tiny training run -------------------------------------------------------------------------------

def test_tiny_training_learns_and_beats_random(training):
    tr, cfg, metrics = training
    for suffix in ('npz', 'metrics.json', 'png'):
        assert (cfg.out / f'dribble_pass.{suffix}').is_file()
    d = metrics['dataset']
    assert d['used'] > 50 and d['used'] + d['ties_dropped'] == d['labelled']
    assert d['used_fraction'] == pytest.approx(d['used'] / d['labelled'], abs=1e-4)
    assert metrics['features']['inputs'] == list(dp.FEATURES)
    # learning happened: the held-out error is below what the majority label would give
    assert metrics['holdout_error'] < metrics['majority_error']
    # 60 fresh configurations (about 36 labelled): with 30 (23 labelled) one label moved the error by 4 points
    result = tr.evaluate(seed=8, episodes=60, weights_dir=cfg.out)
    assert result['learned']['reward']['mean'] > result['random']['reward']['mean']
    assert result['eval_error'] < 0.3
    for split in (result['eval_error_by_label_clarity'], metrics['holdout_by_label_clarity']):
        assert split and all(0.0 <= b['error'] <= 1.0 for b in split.values())
    assert sum(b['n'] for b in result['eval_error_by_label_clarity'].values()) == result['eval_labelled']
    assert sum(b['n'] for b in metrics['holdout_by_label_clarity'].values()) == d['holdout']
    assert 0.0 < result['eval_used_fraction'] <= 1.0
    for weighted in (result['eval_error_weighted_by_margin'], metrics['holdout_error_weighted_by_margin']):
        assert 0.0 <= weighted <= 1.0
    assert result['relabel']['compared'] > 0 and 0.5 <= result['relabel']['agreement'] <= 1.0
    # same seed, same result (on a shorter evaluation, run twice: the same code path at half the cost)
    short, again = (tr.evaluate(seed=9, episodes=15, weights_dir=cfg.out) for _ in range(2))
    assert again['learned'] == short['learned'] and again['relabel'] == short['relabel']
    assert short['relabel']['compared'] > 0


def test_numpy_and_torch_inference_agree(training):
    from torch_twin import torch_forward
    _, cfg, _ = training
    choice = dp.load(cfg.out)
    x = np.random.default_rng(0).uniform(-1, 2, (64, len(dp.FEATURES))).astype(np.float32)
    np.testing.assert_allclose(choice.net(x), torch_forward(choice.net, x), atol=1e-5)


def test_choose_from_a_world_model_in_an_arena(training):
    from il_individual.training import dribble_pass as tr
    _, cfg, _ = training
    choice = dp.load(cfg.out)
    skills = tr.load_skills()
    arena, _, _, receivers = tr.prepare(small(batch=2), np.random.default_rng(2), 2, skills)
    wm = arena.models[0][tr.LEARNER]
    receiver, _ = tr.receiver_of(wm, skills)
    skill, p = choice.choose(wm, 0.7, receiver)
    assert skill in ('pass', 'dribble') and 0.0 <= p <= 1.0 and (skill == 'pass') == (p >= 0.5)
    assert choice.name == 'learned'


def test_missing_or_corrupt_weights_raise_naming_the_file(tmp_path):
    with pytest.raises(nets.WeightsError, match='dribble_pass.npz.*il train dribble-pass'):
        dp.load(tmp_path)
    (tmp_path / 'dribble_pass.npz').write_bytes(b'not a zip file')
    with pytest.raises(nets.WeightsError, match='dribble_pass.npz.*corrupt'):
        dp.load(tmp_path)
    wrong = nets.MLP([np.zeros((3, 1), np.float32)], [np.zeros(1, np.float32)], np.zeros(3, np.float32),
                     np.ones(3, np.float32), 'tanh', 'sigmoid', {})
    wrong.save(tmp_path / 'dribble_pass.npz')
    with pytest.raises(nets.WeightsError, match='19 inputs and 1 sigmoid outputs'):
        dp.load(tmp_path)


def test_a_net_made_for_other_features_is_refused_naming_the_file_and_the_entry(tmp_path):
    """The net is fed FEATURES in their order: a file that records others (here the dribble's cos and sin
    swapped) was made for other code and is refused, not fed these."""
    net = nets.MLP.load(dp.WEIGHTS_DIR / f'{dp.FILE}.npz', dp.NAME)
    assert dp.LearnedChoice(net, STRAIGHT).net is net                 # the shipped net fits
    net.meta = dict(net.meta, features=list(dp.FEATURES[:-2]) + ['drib_sin', 'drib_cos'])
    net.save(tmp_path / f'{dp.FILE}.npz')
    with pytest.raises(nets.WeightsError, match=re.escape(f"{tmp_path / 'dribble_pass.npz'} has meta 'features' = ")
                       + '.*the value this code computes with.*il train dribble-pass'):
        dp.load(tmp_path, STRAIGHT)


def test_a_skills_folder_holding_one_retrained_skill_plays_it_with_the_shipped_others(tmp_path):
    """--skills-dir with only dribble.npz: the scenario loads and records that file for the dribble skill and
    il_skills' shipped files for the rest; a corrupt file there is an error naming it, not a silent fallback."""
    _shipped_skills()
    import shutil

    from il_individual.training import dribble_pass as tr
    shutil.copy(nets.default_path('dribble'), tmp_path / 'dribble.npz')
    files = tr.skill_files(tmp_path)
    assert files['dribble'] == tmp_path / 'dribble.npz'
    assert all(files[s] == nets.default_path(s) for s in SKILLS if s != 'dribble')
    assert tr.describe_skills(tmp_path)['dribble'].startswith(str(tmp_path / 'dribble.npz'))
    assert tr.describe_skills(tmp_path)['pass'].startswith('il_skills/weights/pass.npz (sha256 ')
    assert set(tr.load_skills(tmp_path)) == set(SKILLS)
    (tmp_path / 'dribble.npz').write_bytes(b'not a zip file')
    with pytest.raises(nets.WeightsError, match=f'{tmp_path}.*dribble.npz.*corrupt'):
        tr.load_skills(tmp_path)
