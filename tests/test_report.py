"""`il report DIR`: one page with every layer's learning curves and evaluations beside the paper's figures."""
import html
import json
import subprocess
import sys

from il_cli import report


def test_the_report_shows_every_shipped_policy_its_curve_its_figures_and_the_paper(tmp_path):
    tournament = tmp_path / 'tournament.json'
    tournament.write_text(json.dumps({'learned-vs-random': {'wins': 18, 'draws': 2, 'losses': 0}}))
    out = tmp_path / 'page'
    run = subprocess.run([sys.executable, '-m', 'il_cli.main', 'report', str(out), '--tournament', str(tournament)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    page = (out / 'index.html').read_text()
    policies = [(layer, m) for layer, d in report._weights_dirs() for m in sorted(d.glob('*.metrics.json'))]
    assert len(policies) == 7          # intercept, shoot, pass, dribble, anticipate, dribble-or-pass, captain
    assert f'({len(policies)} policies)' in run.stdout
    for layer, m in policies:
        name = m.name[:-len('.metrics.json')]
        assert f'<h3>{name}</h3>' in page
        assert report.PAPER[name].split(':')[0] in page                 # the paper's figure beside it
        picture = out / f'{layer.split()[0]}-{name}.png'
        assert picture.read_bytes() == m.with_name(f'{name}.png').read_bytes()
        assert f'src="{picture.name}"' in page
    # the figures themselves: the dribble-or-pass net's held-out error, read from its metrics
    held_out = next(json.loads(m.read_text()) for _, m in policies if m.name == 'dribble_pass.metrics.json')[
        'holdout_error']
    assert html.escape(f'"holdout_error": {held_out}') in page
    # the captain's saved evaluation, without its per-match lists
    assert 'captain.eval.json' in page and html.escape('"goal_difference_ci"') in page and 'per_match' not in page
    assert html.escape('"learned-vs-random"') in page and html.escape('"wins": 18') in page


def test_a_layer_without_trained_policies_says_so(tmp_path, monkeypatch):
    empty = tmp_path / 'weights'
    empty.mkdir()
    monkeypatch.setattr(report, '_weights_dirs', lambda: iter([('team strategy', empty)]))
    args = type('Args', (), {'out': tmp_path / 'page', 'tournament': None})()
    assert report.run(args) == 0
    assert 'No trained policy found.' in (tmp_path / 'page' / 'index.html').read_text()


def test_a_tournament_file_missing_or_not_json_is_named_before_anything_is_written(tmp_path):
    table = tmp_path / 'table.txt'
    table.write_text('pairing W D L\nlearned:random 18 2 0\n')          # the table as printed, not --json's
    for path, says in ((tmp_path / 'absent.json', f'cannot read {tmp_path / "absent.json"}: No such file'),
                       (table, f"{table} is not JSON (il tournament --json's output): Expecting value")):
        run = subprocess.run([sys.executable, '-m', 'il_cli.main', 'report', str(tmp_path / 'page'),
                              '--tournament', str(path)], capture_output=True, text=True, timeout=120)
        assert run.returncode == 2 and f'il report: error: --tournament: {says}' in run.stderr, run.stderr
        assert 'Traceback' not in run.stderr
    assert not (tmp_path / 'page').exists()
