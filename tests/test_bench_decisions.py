"""`il bench decisions`: every player's computations of a cycle timed, each kind on its own row."""
import json
import subprocess
import sys

from il_cli.bench_decisions import BASELINE, CHOICE, VISUAL, measure


def test_every_players_cycle_is_timed_once_per_kind():
    r = measure(players=4, cycles=150, seed=1)      # a match whose 150 cycles have a pass (with the shipped weights)
    rows = {row['what']: row for row in r['rows']}
    assert r['rows'][0]['what'] == BASELINE and rows[BASELINE]['calls'] == 8 * 150    # every player, every cycle
    assert rows['individual decision, left (learned)']['calls'] == 600
    assert rows['individual decision, right (scripted)']['calls'] == 600
    skills = {w: row for w, row in rows.items() if w.startswith('skill ')}
    assert sum(row['calls'] for row in skills.values()) == 8 * 150                      # one command each
    assert {'skill intercept', 'skill dribble', 'skill pass'} <= set(skills)
    assert rows[BASELINE]['median_vs_baseline'] == 1.0
    assert 0 < rows[VISUAL]['calls'] < rows[BASELINE]['calls']
    assert rows[VISUAL]['median_us'] > rows[BASELINE]['median_us']
    assert 0 < rows[CHOICE]['calls'] < skills['skill dribble']['calls'] + skills['skill pass']['calls']
    for row in rows.values():
        assert 0.0 < row['median_us'] <= row['p99_us'] <= row['max_us']
        assert row['under_target'] == (row['p99_us'] < 1e3 * r['target_ms'])
    ratio = rows['individual decision, left (learned)']['median_us'] / rows[BASELINE]['median_us']
    assert abs(rows['individual decision, left (learned)']['median_vs_baseline'] - ratio) < 0.02 * ratio + 0.01
    # the same seed plays the same match: the same decisions, whatever the times
    again = {row['what']: row['calls'] for row in measure(players=4, cycles=150, seed=1)['rows']}
    assert again == {w: row['calls'] for w, row in rows.items()}


def test_the_command_prints_a_table_and_one_json_line():
    out = subprocess.run([sys.executable, '-m', 'il_cli.main', 'bench', 'decisions', '--players', '1', '--cycles',
                          '100', '--json'], capture_output=True, text=True, timeout=200)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result['players_per_side'] == 1 and result['cycles'] == 100 and result['target_ms'] == 1.0
    assert 'cycle 100/100' in out.stderr and 'world model update' in out.stderr and 'median' in out.stderr
