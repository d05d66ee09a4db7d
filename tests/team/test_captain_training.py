"""The captain's Q-TD over the formations (il_team.training.captain).

The reward over a 100-cycle window (hand-made ball tracks, and the simulator's own referee resetting the
ball after a goal); Q-TD and its ball-band back-off on a synthetic stand-in for TeamPlay whose best formation
is known (defensive while the ball is in our half, offensive in theirs): the Q-values of the right formation
must end highest; a tiny run on real matches (2 v 2, 2 x 100 cycles) writes the outputs, is reproducible
and is evaluated against every fixed formation and the random captain; bad weights name the file; the
shipped Q-table fits the captain node; `il eval team --matches`.
"""
import json

import numpy as np
import pytest

from il_individual import formations
from il_sim.core.physics import Actions
from il_sim.core.sim import Simulator
from il_skills import nets
from il_team import captain
from il_team.training import captain as T

COLUMNS = sorted(formations.load_dir())


# -- the reward -------------------------------------------------------------------------------------------
def window_reward(xs, resets=None, goals=None) -> float:
    """A decision's reward as play_round sums it: the ball's advance over the window, from its team-frame x at
    the decision (xs[0]) and at every cycle after; resets[k] marks a referee reset of the ball to the centre
    spot between xs[k] and xs[k+1], goals[k] a goal (+1 ours, -1 theirs) there."""
    xs = np.asarray(xs, np.float64)
    return float(T.ball_advance(xs[:-1], xs[1:], resets, goals).sum())


def test_window_reward_is_the_balls_advance():
    assert window_reward([0.0, 5.0, 12.0, 20.0]) == pytest.approx(20.0)
    assert window_reward([10.0, 4.0, -6.0]) == pytest.approx(-16.0)
    # a goal of ours: the ball runs from 40 to 50, then over the line, where the referee puts it back on the
    # centre spot in the same cycle (counted up to the goal line: 2.5); the kick-off resets it again (not
    # counted) and it is played on to 3: 12.5 + 3, where the naive end-minus-start would say -37
    xs = [40.0, 50.0, 0.0, 0.0, 0.0, 3.0]
    goals = [0, 1, 0, 0, 0]
    resets = [False, False, False, True, False]
    assert window_reward(xs, resets, goals) == pytest.approx(15.5)
    # theirs: from -45 over our goal line, -7.5
    assert window_reward([-45.0, 0.0], None, [-1]) == pytest.approx(-7.5)


def test_reward_over_a_100_cycle_window_in_the_simulator():
    """A shot rolls into the opponents' goal; the referee puts the ball back on the centre spot (at the goal
    and again at the kick-off 50 cycles later): the window's reward is the run to the goal line, not the
    jumps back."""
    sim = Simulator(batch=2, n_left=1, n_right=1, seed=0)
    sim.set_play_mode('play_on')
    sim.place_ball(40.0, 0.0, 2.6, 0.0, worlds=[0])      # into the goal
    sim.place_ball(-10.0, 0.0, -1.0, 0.0, worlds=[1])    # rolling back towards our goal
    prev = sim.world.ball_pos[:, 0].astype(np.float64).copy()
    start = prev.copy()
    total = np.zeros(2)
    for _ in range(100):
        report = sim.step(Actions.idle(2, 2))
        d, prev = T.cycle_advance(sim.world, report, prev)
        total += d
    assert sim.world.score[0].tolist() == [1, 0]
    assert abs(sim.world.ball_pos[0, 0]) < 1e-6                      # back on the centre spot
    assert total[0] == pytest.approx(52.5 - 40.0)                   # the run to the goal line only
    assert total[1] == pytest.approx(sim.world.ball_pos[1, 0] - start[1])   # no reset: end minus start
    assert total[1] < -5.0


# -- Q-TD on a scenario with an obvious best formation ----------------------------------------------------
class ObviousEnv:
    """A stand-in for MatchEnv: the ball's band wanders; per cycle the ball advances 0.1 m with the right
    formation (defensive in bands 0-2, offensive in 3-5), 0 with half_half, -0.1 with the wrong one, plus
    noise. Other state parts vary too, so states are many and most are seen rarely."""

    def __init__(self, batch, seed, cycles=1000, period=100):
        self.batch, self.cycles, self.period = batch, cycles, period
        self.rng = np.random.default_rng(seed)
        self.band = self.rng.integers(0, 6, batch)
        self.formation = ['half_half'] * batch
        self.t = 0

    def observe(self):
        pass

    def state(self, b):
        parts = {'us_band': int(self.rng.integers(1, 4)), 'us_spread': int(self.rng.integers(0, 3)),
                 'them_band': 3, 'them_spread': 1, 'ball_band': int(self.band[b])}
        return captain.state_index(parts)

    def set_formation(self, b, name):
        self.formation[b] = name

    def act(self):
        good = ['defensive' if band < 3 else 'offensive' for band in self.band]
        d = np.array([0.1 if f == g else (0.0 if f == 'half_half' else -0.1)
                      for f, g in zip(self.formation, good)]) + self.rng.normal(0, 0.3, self.batch)
        self.t += 1
        if self.t % self.period == 0:
            self.band = np.clip(self.band + self.rng.integers(-1, 2, self.batch), 0, 5)
        return d

    def score(self):
        return np.zeros((self.batch, 2), int)


def test_q_values_move_towards_the_obvious_best_formation(tmp_path):
    cfg = T.Config(seed=1, out=tmp_path, matches=120, batch=4, epsilon_start=1.0, epsilon_end=0.3,
                   choice='scripted')
    m = T.train(cfg, env_factory=lambda setting, opp, seed: ObviousEnv(len(opp), seed))
    table = nets.QTable.load(tmp_path / 'captain.npz', 'captain')
    assert table.meta['formations'] == COLUMNS and table.q.shape == (1944, 3)
    d, o = COLUMNS.index('defensive'), COLUMNS.index('offensive')
    # the band table: the right formation highest in every band
    for band in range(6):
        q = m['band_q'][str(band)]
        assert max(q, key=q.get) == ('defensive' if band < 3 else 'offensive'), (band, q)
    # the shipped table: greedy picks the right formation in (nearly) every visited state, and everywhere
    # else by the back-off
    visited = table.visits.sum(1) > 0
    bands = np.arange(1944) % 6
    right = np.where(bands < 3, d, o)
    assert (np.argmax(table.q, 1) == right)[visited].mean() > 0.9
    assert (np.argmax(table.q, 1) == right)[~visited].all()
    captain_ = captain.LearnedCaptain(table, COLUMNS)
    assert captain_.choose(captain.state_index({'us_band': 2, 'us_spread': 1, 'them_band': 3, 'them_spread': 1,
                                                 'ball_band': 5})) == 'offensive'
    # and the rewards of the greedy choices rose over training
    assert m['training']['reward_per_window_second_half'] > m['training']['reward_per_window_first_half'] + 2.0
    assert (tmp_path / 'captain.png').is_file() and (tmp_path / 'captain.metrics.json').is_file()


class OneBestEnv(ObviousEnv):
    """half_half is the best formation everywhere (+0.05 m a cycle: +5 m a window), the others 0, under a
    window noise of 25 m (about the real one): the band tables alone chase noise, the overall back-off
    keeps the captain on half_half."""

    def act(self):
        d = np.array([0.05 if f == 'half_half' else 0.0 for f in self.formation]) \
            + self.rng.normal(0, 2.5, self.batch)
        self.t += 1
        if self.t % self.period == 0:
            self.band = np.clip(self.band + self.rng.integers(-1, 2, self.batch), 0, 5)
        return d


def test_overall_backoff_keeps_the_best_formation_under_noise(tmp_path):
    h = COLUMNS.index('half_half')
    picks = {}
    for name, kw in (('plain', dict(alpha=0.1, prior_visits=0.0, band_prior_visits=0.0)), ('backoff', {})):
        out = tmp_path / name
        T.train(T.Config(seed=3, out=out, matches=80, batch=4, choice='scripted', **kw),
                env_factory=lambda setting, opp, seed: OneBestEnv(len(opp), seed))
        table = nets.QTable.load(out / 'captain.npz', 'captain')
        picks[name] = float((np.argmax(table.q, 1) == h).mean())
    assert picks['backoff'] > 0.95, picks
    assert picks['backoff'] > picks['plain'] + 0.1, picks


def test_td_step_and_backoff():
    L = T.Learner(3, alpha=0.5, gamma=0.9, prior_visits=4.0)
    s, s2 = 7, 13
    L.update(s, 2, 10.0, None)                    # first visit: averages (step 1): Q = 10
    assert L.q[s, 2] == pytest.approx(10.0) and L.qc[s % 6, 2] == pytest.approx(10.0)
    assert L.values(s)[2] == pytest.approx(10.0)    # band and state agree
    L.update(s2, 0, 0.0, s)                       # bootstraps from max Q'(s) = 10
    assert L.q[s2, 0] == pytest.approx(9.0)
    unseen = 6 * 100 + s % 6                        # same ball band, never visited: the band's values
    np.testing.assert_allclose(L.values(unseen), L.qc[s % 6])


def test_three_level_backoff():
    L = T.Learner(3, alpha=0.01, gamma=0.0, prior_visits=2.0, band_prior_visits=3.0)
    for _ in range(3):
        L.update(1, 1, 6.0, None)                 # band 1, half_half: 6 (3 visits)
    L.update(1, 2, 2.0, None)                     # band 1, offensive: 2 (1 visit)
    L.update(2, 1, 0.0, None)                     # band 2, half_half: 0 (1 visit)
    np.testing.assert_allclose(L.qg[0], [0.0, 4.5, 2.0])         # overall: the means; defensive untried
    # band 1 lies 1.125 above the overall values (visit-weighted: (3 x 1.5 + 1 x 0) / 4); its differences
    # shrink towards the overall ones moved to that level
    level = (3 * (6.0 - 4.5) + 1 * (2.0 - 2.0)) / 4
    band1 = [level, (3 * 6.0 + 3 * (4.5 + level)) / 6, (1 * 2.0 + 3 * (2.0 + level)) / 4]
    np.testing.assert_allclose(L.band_values(1), band1)
    np.testing.assert_allclose(L.band_values(2), [-4.5, 0.0, 2.0 - 4.5])     # one formation tried: its level
    np.testing.assert_allclose(L.band_values(5), L.qg[0])        # an unseen band: the overall values
    state_level = (3 * (6.0 - band1[1]) + 1 * (2.0 - band1[2])) / 4
    assert L.values(1)[1] == pytest.approx((3 * 6.0 + 2 * (band1[1] + state_level)) / 5)
    np.testing.assert_allclose(L.values(6 * 7 + 1), band1)       # an unseen state of band 1: the band's
    assert L.values(6 * 7 + 5)[0] == 0.0                          # unseen state and band, untried formation


def test_backoff_does_not_favour_the_formation_tried_less_where_the_ball_is_lost():
    """Band 5 (the ball at the opponents' goal line, where it is mostly lost) lies some 27 m below the overall
    values. Offensive is the better formation there (-25 against -27 m) and overall (+2 against 0). Shrunk
    towards the overall values' level, half_half, tried 5 times against offensive's 30, was pulled up most
    and looked best (-1.3 against -4.2)."""
    L = T.Learner(3, alpha=0.01, gamma=0.0, prior_visits=1e5, band_prior_visits=100.0)
    L.qg[0], L.visits_g[0] = [-3.0, 0.0, 2.0], [800, 1000, 1800]
    L.qc[5], L.visits_c[5] = [-40.0, -27.0, -25.0], [2, 5, 30]
    band5 = L.band_values(5)
    assert int(np.argmax(band5)) == COLUMNS.index('offensive'), band5
    assert band5[2] == pytest.approx(-25.0, abs=1.0) and band5[1] == pytest.approx(-27.0, abs=1.0)
    assert int(np.argmax(L.values(6 * 11 + 5))) == COLUMNS.index('offensive')     # and the states of band 5


def test_alpha_0_averages_every_target():
    L = T.Learner(3, alpha=0.0, gamma=0.0, prior_visits=0.0)
    targets = np.random.default_rng(0).normal(5.0, 25.0, 2000)
    for r in targets:
        L.update(3, 2, float(r), None)
    assert L.q[3, 2] == pytest.approx(targets.mean()) and L.qg[0, 2] == pytest.approx(targets.mean())
    assert T.Config(alpha=0.0).alpha == 0.0           # a valid setting, not a ConfigError


# -- real matches ------------------------------------------------------------------------------------------
TINY = dict(players=2, half_time=100, matches=2, batch=2, captain=2, choice='scripted')


@pytest.fixture(scope='module')
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp('captain')
    return out, T.train(T.Config(seed=4, out=out, **TINY))


def test_tiny_training_run_on_real_matches(tiny, tmp_path):
    out, m = tiny
    table = nets.QTable.load(out / 'captain.npz', 'captain')
    assert table.meta['formations'] == COLUMNS and table.meta['states'] == 1944
    assert table.meta['players'] == 2 and table.meta['half_time'] == 100 and table.meta['decision_period'] == 100
    assert m['decisions'] == 2 * 2 and int(table.visits.sum()) == 4          # 200 cycles, a decision every 100
    ev = m['window_reward_by_ball_band']
    assert sum(c['n'] for c in ev['all'].values()) == 4
    assert sum(c['n'] for b in range(6) for c in ev.get(str(b), {}).values()) == 4
    assert sum(m['global_visits'].values()) == 4
    assert len(m['curve']['goal_difference']) == 2
    assert np.isfinite(table.q).all()
    again = T.train(T.Config(seed=4, out=tmp_path, **TINY))
    np.testing.assert_array_equal(nets.QTable.load(tmp_path / 'captain.npz', 'captain').q, table.q)
    assert again['curve'] == m['curve']


def test_evaluation_against_the_fixed_formations_and_random(tiny):
    out, _ = tiny
    r = T.evaluate(seed=2, episodes=2, weights_dir=out)
    assert set(r['captains']) == {'learned', 'random'} | {f'fixed:{c}' for c in COLUMNS}
    for res in r['captains'].values():
        lo, hi = res['goal_difference_ci']
        assert lo <= res['goal_difference'] <= hi and res['matches'] == 2
        assert len(res['per_match_ball_advance']) == 2
    assert sum(sum(v.values()) for v in r['captains']['learned']['choices_by_ball_band'].values()) == 2 * 2
    assert r['best_fixed'].startswith('fixed:') and isinstance(r['target_met'], bool)
    assert set(r['learned_minus']) == set(r['captains']) - {'learned'}
    assert r['target_met'] == (r['learned_minus'][r['best_fixed']]['goal_difference_ci'][0] > 0)
    json.dumps(r)


def test_fixed_opponent_sets_its_formation():
    env = T.MatchEnv(2, 100, 2, 'scripted', ['fixed:offensive', 'fixed:defensive'], 100, seed=0)
    env.observe()
    env.act()
    assert [f['right'] for f in env.play.formation] == ['offensive', 'defensive']


def test_bad_weights_name_the_file(tmp_path):
    with pytest.raises(nets.WeightsError, match='captain.npz'):
        T.evaluate(0, 1, tmp_path)
    (tmp_path / 'captain.npz').write_bytes(b'not a zip')
    with pytest.raises(nets.WeightsError, match='captain.npz.*il train captain'):
        T.evaluate(0, 1, tmp_path)


def test_bad_config():
    with pytest.raises(ValueError, match='opponents'):
        T.parse_opponents('fixed:nowhere', COLUMNS)
    with pytest.raises(ValueError, match='captain'):
        T.MatchEnv(2, 100, 5, 'scripted', ['random'], 100, seed=0)


# -- the shipped Q-table and the command line --------------------------------------------------------------
def test_shipped_table_fits_the_captain_node():
    table = nets.QTable.load(T.DEFAULT_OUT / 'captain.npz', 'captain')
    assert table.q.shape == (captain.N_STATES, len(table.meta['formations']))
    assert set(table.meta['formations']) <= set(COLUMNS)
    learned = captain.LearnedCaptain(table, COLUMNS)
    assert learned.choose(0) in COLUMNS
    metrics = json.loads((T.DEFAULT_OUT / 'captain.metrics.json').read_text())
    assert metrics['states_visited'] == int((table.visits.sum(1) > 0).sum())


def test_cli_eval_team_takes_matches(monkeypatch):
    from il_cli import main as cli
    args = cli.build_parser().parse_args(['eval', 'team', '--matches', '3', '--seed', '5', '--json'])
    assert (args.policy, args.episodes, args.seed, args.json) == ('captain', 3, 5, True)
    from il_cli import train as cli_train
    assert cli_train.TRAINERS['captain'] == 'il_team.training.captain'
