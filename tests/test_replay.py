"""`il replay`: a match log's summary (score, goals, skills chosen, the digest of its ground truth), its
pictures, and clear refusals of cycles or a view the log does not hold, and of a picture that cannot be
written."""
import json
import subprocess
import sys

import pytest


def player(side, unum, x):
    return {'side': side, 'unum': unum, 'x': x, 'y': 0.0, 'vx': 0.0, 'vy': 0.0, 'body': 0.0, 'neck': 0.0,
            'stamina': 8000.0, 'effort': 1.0, 'recovery': 1.0, 'view_width': 'normal'}


@pytest.fixture()
def log(tmp_path):
    """40 cycles of a 1 v 1: a goal for the left at cycle 12, one for the right at 30, the left dribbling."""
    lines = []
    for c in range(41):
        score = (int(c >= 12), int(c >= 30))
        mode = 'goal_l' if c == 12 else 'goal_r' if c == 30 else 'play_on'
        lines.append(json.dumps({
            'cycle': c, 'play_mode': mode, 'score_left': score[0], 'score_right': score[1],
            'ball': {'x': c * 0.5, 'y': 0.0, 'vx': 0.5, 'vy': 0.0},
            'players': [player('left', 1, c * 0.5 - 0.5), player('right', 1, 20.0)],
            'strategy': {'left': {'formation': 'offensive'}},
            'decisions': {'left/1': {'skill': 'dribble' if c % 4 else 'pass'}, 'right/1': {'skill': 'intercept'}}}))
    path = tmp_path / 'match.jsonl'
    path.write_text('\n'.join(lines) + '\n')
    return path


def il(*args):
    return subprocess.run([sys.executable, '-m', 'il_cli.main', 'replay', *map(str, args)], capture_output=True,
                          text=True, timeout=120)


def test_the_summary_tells_the_score_the_goals_and_the_skills(log):
    out = il(log, '--json')
    assert out.returncode == 0, out.stderr
    s = json.loads(out.stdout)
    assert s['cycles'] == 40 and s['score'] == [1, 1] and s['final_play_mode'] == 'play_on'
    assert s['goals'] == [{'cycle': 12, 'side': 'left', 'score': '1:0'}, {'cycle': 30, 'side': 'right', 'score': '1:1'}]
    assert s['skills'] == {'left': {'dribble': 30, 'pass': 11}, 'right': {'intercept': 41}}
    text = il(log).stdout
    assert 'final score 1:1' in text and 'goal for left at cycle 12 -> 1:0' in text
    assert 'left skills chosen (player-cycles): dribble 30, pass 11' in text


def test_lines_damaged_anywhere_are_skipped_and_counted_and_every_other_cycle_kept(log, tmp_path):
    """A log damaged on disk (a line of garbage, of bytes that are not UTF-8, of JSON that is no cycle's record)
    loses those lines only: the cycles after them still count, and il replay says how many it skipped."""
    lines = log.read_bytes().splitlines()
    damaged = tmp_path / 'damaged.jsonl'
    damaged.write_bytes(b'\n'.join(lines[:10] + [b'{"cycle": 10, "pla', b'\xff\xfe garbage', b'5', b'{"cycle": "x"}']
                                   + lines[14:]) + b'\n{"cut short by a cr')
    out = il(damaged, '--json')
    assert out.returncode == 0, out.stderr
    s = json.loads(out.stdout)
    assert s['cycles'] == 40 and s['score'] == [1, 1] and len(s['goals']) == 2
    assert 'skipped 5 line(s)' in out.stderr


DAMAGED_BUT_JSON = [
    lambda r: r.update(decisions=['left/1']),
    lambda r: r['decisions'].update({'left/1': 'dribble'}),
    lambda r: r['decisions']['left/1'].update(skill=['dribble']),
    lambda r: r.update(strategy={'left': 'offensive'}),
    lambda r: r['strategy']['left'].update(formation=7),
    lambda r: r.update(players=[1, 2]),
    lambda r: r['players'][0].pop('side'),
    lambda r: r['players'][1].update(side='middle'),
    lambda r: r['players'][0].update(unum='1'),
    lambda r: r['players'][1].update(body=float('nan')),
    lambda r: r['players'][0].update(x=10 ** 400),
    lambda r: r['players'][1].update(view_width=None),
    lambda r: r['ball'].pop('x'),
    lambda r: r['ball'].update(y='0'),
]


@pytest.mark.parametrize('damage', DAMAGED_BUT_JSON)
def test_a_damaged_line_that_is_still_json_is_skipped_and_counted(log, tmp_path, damage):
    """A record whose fields the summary or the pictures read are of another type, or missing: not a cycle's."""
    from il_cli.render import read_log
    records = [json.loads(line) for line in log.read_text().splitlines()]
    damage(records[20])
    damaged = tmp_path / 'damaged.jsonl'
    damaged.write_text('\n'.join(json.dumps(r) for r in records) + '\n')
    kept, skipped = read_log(damaged)
    assert skipped == 1 and [r['cycle'] for r in kept] == [c for c in range(41) if c != 20]


def test_a_log_with_lines_damaged_but_json_is_summed_up_and_drawn_without_them(log, tmp_path):
    records = [json.loads(line) for line in log.read_text().splitlines()]
    for damage, cycle in zip(DAMAGED_BUT_JSON, range(1, 41, 3)):      # the last cycle's record among them
        damage(records[cycle])
    damaged = tmp_path / 'damaged.jsonl'
    damaged.write_text('\n'.join(json.dumps(r) for r in records) + '\n')
    out = il(damaged, '--json', '--render', tmp_path / 'pic')
    assert out.returncode == 0 and 'Traceback' not in out.stderr, out.stderr
    assert f'skipped {len(DAMAGED_BUT_JSON)} line(s)' in out.stderr
    s = json.loads(out.stdout.splitlines()[0])
    assert s['cycles'] == 39 and s['score'] == [1, 1]
    assert (tmp_path / 'pic.png').is_file() and (tmp_path / 'pic.gif').is_file()


def test_the_ground_truth_digest_tells_two_matches_apart_and_leaves_the_layers_out(log, tmp_path):
    """Two runs of one match may log the layers' decisions as they arrived in another order: one digest for
    both. One coordinate of one cycle otherwise is another match."""
    lines = log.read_text().splitlines()
    other_layers = tmp_path / 'other_layers.jsonl'
    other_layers.write_text('\n'.join(json.dumps({**json.loads(line), 'decisions': {}, 'strategy': {}})
                                      for line in lines) + '\n')
    moved = [json.loads(line) for line in lines]
    moved[25]['ball']['y'] = 1e-9
    other_match = tmp_path / 'other_match.jsonl'
    other_match.write_text('\n'.join(json.dumps(r) for r in moved) + '\n')
    digests = {}
    for path in (log, other_layers, other_match):
        out = il(path, '--json')
        assert out.returncode == 0, out.stderr
        digests[path.stem] = json.loads(out.stdout)['ground_truth_sha256']
    assert len(digests['match']) == 64 and int(digests['match'], 16) >= 0
    assert digests['other_layers'] == digests['match'] != digests['other_match']
    assert f"ground truth sha256 (every cycle's state, score and play mode): {digests['match']}" in il(log).stdout


def test_render_writes_the_snapshots_and_the_replay(log, tmp_path):
    # OUT.png and OUT.gif: a suffix of OUT's own is kept, not replaced
    out = il(log, '--render', tmp_path / 'pic.v2', '--cycles', '0,20,40', '--view', 'right/1')
    assert out.returncode == 0, out.stderr
    png, gif = tmp_path / 'pic.v2.png', tmp_path / 'pic.v2.gif'
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' and gif.read_bytes()[:6] in (b'GIF89a', b'GIF87a')
    assert f'wrote {png}' in out.stdout and f'wrote {gif}' in out.stdout


@pytest.mark.parametrize('flags, says', [
    (['--cycles', '20,99'], '--cycles: the log holds cycles 0..40, not [99]'),
    (['--cycles', '2,x'], "not comma-separated integers: '2,x'"),
    (['--view', 'left/7'], "--view: 'left/7' is not a player of this match (side/unum, e.g. left/1: left/1, right/1)"),
    (['--render', '/proc/il-no-such-dir/pic'], '--render: cannot write into /proc/il-no-such-dir'),
    (['--render', ''], "argument --render: '' names no file: OUT of OUT.png and OUT.gif, e.g. runs/pic"),
    (['--render', '..'], "argument --render: '..' names no file"),
])
def test_what_the_log_does_not_hold_is_refused_before_drawing(log, tmp_path, flags, says):
    out = il(log, '--render', tmp_path / 'pic', *flags)          # a later --render takes the place of this one
    assert out.returncode == 2 and says in out.stderr, out.stderr
    assert 'Traceback' not in out.stderr and not (tmp_path / 'pic.png').exists()


def test_il_match_says_in_one_line_that_a_log_without_a_cycle_has_nothing_to_draw(tmp_path, capsys):
    # a match stopped before its first cycle's record: the pictures give way, the result (printed after) stays
    from il_cli.match import render_pictures
    empty = tmp_path / 'match.jsonl'
    empty.write_text('')
    render_pictures(empty, tmp_path / 'pic')
    assert capsys.readouterr().out == f'no pictures: {empty} holds no cycle to draw\n'
    assert list(tmp_path.iterdir()) == [empty]


def test_il_match_says_in_one_line_that_a_picture_it_cannot_write_is_not_drawn(log, tmp_path, capsys):
    # the folder checked before the match may fail it after (a full disk, a folder in the way of the file): one
    # line, and the result after it
    from il_cli.match import render_pictures
    (tmp_path / 'pic.png').mkdir()
    render_pictures(log, tmp_path / 'pic')
    assert capsys.readouterr().out == f'no pictures: cannot write {tmp_path / "pic.png"}: Is a directory\n'


def test_a_picture_il_replay_cannot_write_is_one_line_and_exit_code_2(log, tmp_path):
    (tmp_path / 'pic.png').mkdir()
    out = il(log, '--render', tmp_path / 'pic')
    assert out.returncode == 2 and 'Traceback' not in out.stderr, out.stderr
    assert out.stderr == f'il replay: error: --render: cannot write {tmp_path / "pic.png"}: Is a directory\n'


def test_il_match_draws_the_field_beside_its_log_under_the_logs_name_and_never_over_the_log(log, tmp_path, capsys):
    # what il match draws by default: OUT.png alone (no replay), OUT the log's name less its suffix
    from il_cli.match import picture_beside, render_pictures
    assert picture_beside(log) == tmp_path / 'match'
    assert picture_beside(tmp_path / 'seed3.v2.jsonl') == tmp_path / 'seed3.v2'
    assert picture_beside(tmp_path / 'plain') == tmp_path / 'plain'
    assert picture_beside(tmp_path / 'match.png') == tmp_path / 'match.png'      # -> match.png.png
    render_pictures(log, picture_beside(log), png_of_cycles_to=40)
    png = tmp_path / 'match.png'
    assert capsys.readouterr().out == f'wrote {png}\n'
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' and sorted(tmp_path.iterdir()) == [log, png]


def test_the_six_cycles_drawn_are_read_alone_from_a_log_whatever_its_damage(log, tmp_path):
    # what il match's picture holds of a log: the records of six cycles spread over it, every line still checked
    from il_cli.render import read_log, snapshot_cycles
    assert snapshot_cycles(0, 40) == [0, 8, 16, 24, 32, 40] and snapshot_cycles(0, 3) == [0, 1, 2, 3]
    damaged = tmp_path / 'damaged.jsonl'
    damaged.write_text(log.read_text().replace('{"cycle": 5,', '{"cycle": 5', 1))
    kept, skipped = read_log(damaged, set(snapshot_cycles(0, 40)))
    assert [r['cycle'] for r in kept] == [0, 8, 16, 24, 32, 40] and skipped == 1


def test_il_matchs_picture_of_a_log_that_lost_its_last_cycle_draws_the_five_snapshots_it_holds(log, tmp_path,
                                                                                                 capsys):
    # the six cycles are chosen once, from the match's last cycle, not again from what the damaged log kept
    from il_cli.match import render_pictures
    damaged = tmp_path / 'lost_last.jsonl'
    damaged.write_text(''.join(line for line in log.read_text().splitlines(keepends=True)
                               if not line.startswith('{"cycle": 40,')))
    render_pictures(damaged, tmp_path / 'pic', png_of_cycles_to=40)
    assert capsys.readouterr().out == f'wrote {tmp_path / "pic.png"}\n'
    ihdr = (tmp_path / 'pic.png').read_bytes()[16:24]
    assert (int.from_bytes(ihdr[:4], 'big'), int.from_bytes(ihdr[4:], 'big')) == (1500, 700)   # 3 x 2 panels
