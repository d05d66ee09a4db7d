"""Bad flags, missing or corrupt weights, broken formation files, unknown implementations: one clear line,
a non-zero exit, never a traceback."""
import json
import os
import signal
import subprocess
import sys

import pytest

from il_cli.processes import python_node
from il_individual import formations


def il(*args, timeout=60, cwd=None):
    return subprocess.run([sys.executable, '-m', 'il_cli.main', *args], capture_output=True, text=True,
                          timeout=timeout, cwd=cwd)


@pytest.mark.parametrize('args, says', [
    (['match', '--players', '12'], '--players must be 1..11'),
    (['match', '--left-captain', 'bogus'], "unknown implementation 'bogus'"),
    (['match', '--left-individual', 'psychic'], "unknown implementation 'psychic'"),
    (['match', '--no-such-flag'], 'unrecognized arguments'),
    (['match', '--mode', 'fast'], "invalid choice: 'fast'"),
    (['match', '--command-timeout', '0'], '--command-timeout must be in (0, 60]'),
    (['match', '--startup-timeout', 'nan'], '--startup-timeout must be a number of seconds > 0, got nan'),
    (['match', '--startup-timeout', '-5'], '--startup-timeout must be a number of seconds > 0, got -5.0'),
    (['match', '--left-host', "'unclosed"], '--left-host: cannot read'),
    (['match', '--right-individual', 'cmd:my_node {bogus}'], '--right-individual: bad placeholder'),
    (['match', '--right-individual', 'cmd:my_node {side.x}'],
     "--right-individual: bad placeholder in 'cmd:my_node {side.x}' ('str' object has no attribute 'x')"),
    (['match', '--left-captain', 'cmd:my_node {unum[0]}'],
     "--left-captain: bad placeholder in 'cmd:my_node {unum[0]}' ('int' object is not subscriptable)"),
    (['match', '--left-skills', 'cmd:my_node {unum:q}'], "--left-skills: bad placeholder in 'cmd:my_node {unum:q}'"),
    (['match', '--left-skills', 'cmd:'], "--left-skills: 'cmd:' names no program to run"),
    (['match', '--left-captain', 'fixed:nowhere'], "--left-captain: no formation 'nowhere' in 'fixed:nowhere' "
                                                   '(one of defensive, half_half, offensive)'),
    (['match', '--left-weights', '/nonexistent/weights'], '--left-weights: no such folder: /nonexistent/weights'),
    (['match', '--right-weights', '/'], '--right-weights: / lacks intercept.npz, shoot.npz, pass.npz, dribble.npz, '
                                        'anticipate.npz (copy the shipped file of each layer not retrained there)'),
    (['match', '--left-weights', '/'], '--left-weights: / lacks intercept.npz, shoot.npz, pass.npz, dribble.npz, '
                                       'anticipate.npz, dribble_pass.npz, captain.npz'),
    (['match', '--right', 'chase', '--right-weights', '/'], '--right-weights: the right team plays no learned layer'),
    (['train', 'shoot', '--lower-dir', '/nonexistent/stack'], 'lower_dir (--lower-dir): no such folder: /nonexistent'),
    (['tournament', '--pairings', 'learned-random'], 'is not LEFT:RIGHT'),
    (['tournament', '--pairings', 'learned:random,learned:scripted,learned:random'],
     "--pairings: 'learned:random' is given twice"),
    (['tournament', '--seed', str(2 ** 63 - 2), '--matches', '3'],
     f"--seed {2 ** 63 - 2} with --matches 3: the last match's seed would be above the largest, 2^63 - 1"),
    (['tournament', '--right-weights', '/nonexistent/weights'], '--right-weights: no such folder: /nonexistent'),
    (['tournament', '--jobs', '0'], '--jobs must be 1..116'),
    (['tournament', '--domains', '215,216', '--jobs', '3'], '--jobs must be 1..2 (a domain of --domains'),
    (['tournament', '--domains', '20-25,150'], '--domains: 150 is not one of 1-100, 215-231'),
    (['tournament', '--domains', 'x'], "--domains: not a ROS_DOMAIN_ID or a range A-B: 'x'"),
    (['eval', 'pass', '--weights-dir', '/nonexistent/weights'], 'pass.npz not found'),
    (['replay', '/nonexistent/match.jsonl'], 'no match log'),
    (['bench', 'sim', '--batches', 'x'], "not comma-separated integers: 'x'"),
    (['train', 'anticipate', '--mirror', 'maybe'], "argument --mirror: not true or false: 'maybe'"),
    (['bench', 'decisions', '--players', '12'], '--players must be 1..11'),
    (['frobnicate'], 'invalid choice'),
    (['match', '--seed', '-1'], 'argument --seed: must be 0 or more, got -1'),
    (['match', '--seed', str(2 ** 64)], 'argument --seed: must be at most 2^63 - 1'),
    (['match', '--half-time', str(10 ** 20)], "il match: error: --half-time must be 1..100000000, got "
                                               '100000000000000000000\n'),
    (['match', '--players', '0', '--cycles', '-1', '--half-time', '0', '--command-timeout', '61'],
     '--players must be 1..11, got 0; --cycles must be >= 0, got -1; --half-time must be 1..100000000, got 0; '
     '--command-timeout must be in (0, 60] s, got 61.0'),
    (['tournament', '--half-time', '0'], "il tournament: error: --half-time must be 1..100000000, got 0\n"),
    (['tournament', '--matches', '0', '--players', '12'],
     '--matches must be at least 1, got 0; --players must be 1..11, got 12'),
    (['tournament', '--seed', 'x'], "argument --seed: not an integer: 'x'"),
    (['tournament', '--matches', '0'], '--matches must be at least 1'),
    (['eval', 'pass', '--seed', '-2'], 'argument --seed: must be 0 or more'),
    (['eval', 'team', '--matches', '0'], '--matches must be at least 1, got 0'),
    (['eval', 'dribble-pass', '--episodes', '-3'], '--episodes must be at least 1, got -3'),
    (['bench', 'sim', '--batches', '0'], '--batches must be batch sizes of at least 1'),
    (['bench', 'match', '--sizes', '12'], '--sizes must be players a side, 1..11'),
    (['bench', 'match', '--repeat', '0'], '--cycles and --repeat at least 1, got [1, 5, 11], 300, 0'),
    (['bench', 'decisions', '--seed', '-1'], 'argument --seed: must be 0 or more'),
    (['train', 'dribble-pass', '--configurations', '0'], 'configurations (--configurations) must be in [1, inf)'),
    (['train', 'captain', '--lr', '1'], 'unrecognized arguments: --lr'),
    (['train', 'captain', '--gamma', 'nan', '--captain', '9'],
     'gamma (--gamma) must be a finite number, got nan; captain (9) must not be above players (5)'),
    (['train', 'captain', '--opponents', 'fixed:nowhere'], "opponents: unknown captain 'fixed:nowhere'"),
    (['train', 'captain', '--out', '/proc/il-no-such-dir'], 'out (--out): cannot write into /proc/il-no-such-dir'),
    (['match', '--log', '/proc/il-no-such-dir/m.jsonl'], '--log: cannot write into /proc/il-no-such-dir'),
    (['match', '--render', '/proc/il-no-such-dir/pic'], '--render: cannot write into /proc/il-no-such-dir'),
    (['match', '--render', '/'], "argument --render: '/' names no file: OUT of OUT.png and OUT.gif, e.g. runs/pic"),
    (['match', '--render', '.'], "argument --render: '.' names no file"),
    (['match', '--render', 'pic', '--no-pictures'], 'argument --no-pictures: not allowed with argument --render'),
    (['match', '--log', 'x.run'], '--log: x.run is named as the folder of its keys and node logs (x.run): name it '
                                  'otherwise, e.g. x.jsonl'),
    (['match', '--log', '/proc'], '--log: /proc is a folder: name the log file, e.g. /proc/match.jsonl'),
    (['tournament', '--out', '/proc/il-no-such-dir'], '--out: cannot write into /proc/il-no-such-dir'),
    (['report', '/proc/il-no-such-dir'], 'report folder: cannot write into /proc/il-no-such-dir'),
    (['train', 'dribble-pass', '--data', '/proc/il-no-such-dir/d.npz'],
     'data (--data): cannot write into /proc/il-no-such-dir'),
])
def test_cli_refuses_with_one_clear_line(args, says, tmp_path):
    out = il(*args, cwd=tmp_path)
    assert out.returncode != 0
    assert says in out.stderr, out.stderr
    assert 'Traceback' not in out.stderr + out.stdout
    assert list(tmp_path.iterdir()) == []          # refused before anything is written (no runs/<time>/)


def test_torch_is_loaded_only_to_train_a_net():
    """torch costs a process ~2.5 s and ~190 MB: every trainer's module, and so every `il eval`, `--help` and
    refused flag, goes without it; the back-prop training (train_mlp) loads it."""
    code = ('import contextlib, io, sys\n'
            'from il_cli.main import main\n'
            'from il_cli.train import TRAINERS, _module\n'
            'for name in TRAINERS: _module(name)\n'
            'with contextlib.redirect_stderr(io.StringIO()): codes = [main(["train", "pass", "--lr", "nan"]), '
            'main(["train", "captain", "--gamma", "nan"])]\n'
            'assert codes == [2, 2], codes\n'
            'assert "torch" not in sys.modules, "torch imported"\n'
            'from il_skills.training.common import train_mlp\n'
            'import numpy as np\n'
            'train_mlp(np.zeros((8, 2)), np.zeros((8, 1)), hidden=(2,), output="sigmoid", epochs=1, lr=0.1, '
            'batch_size=4, seed=0, desc="t")\n'
            'assert "torch" in sys.modules\n')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr


def test_a_log_file_that_cannot_be_opened_is_named_before_any_process_starts(tmp_path):
    log = tmp_path / 'match.jsonl'
    log.symlink_to('/proc/il-no-such-dir/match.jsonl')       # the folder is writable, the file cannot be made
    out = il('match', '--players', '1', '--log', str(log))
    assert out.returncode == 2, out.stderr
    assert f'--log: cannot write {log}: No such file or directory' in out.stderr, out.stderr
    assert 'Traceback' not in out.stderr and 'started' not in out.stdout


def test_a_file_where_the_match_would_keep_its_keys_and_node_logs_is_named_before_any_process_starts(tmp_path):
    (tmp_path / 'match.run').write_text('not a folder')
    out = il('match', '--players', '1', '--log', str(tmp_path / 'match.jsonl'))
    assert out.returncode == 2, out.stderr
    assert f'--log: {tmp_path / "match.run"}, the folder of the keys and node logs beside the log, is a file' in \
        out.stderr, out.stderr
    assert 'Traceback' not in out.stderr and 'started' not in out.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == ['match.run']        # the log was not opened


def test_a_program_that_is_not_there_is_named_and_nothing_is_left_running(tmp_path):
    out = il('match', '--players', '1', '--left-host', 'no-such-host-command', '--log', str(tmp_path / 'm.jsonl'))
    assert out.returncode == 2, out.stderr
    assert 'cannot start /left/p1/skills (no-such-host-command)' in out.stderr
    assert 'Traceback' not in out.stderr + out.stdout
    sim_log = tmp_path / 'm.run' / 'logs' / 'sim.log'
    assert sim_log.is_file()                   # the simulator had started, and was stopped with the match
    leftover = subprocess.run(['pgrep', '-f', f'keys_dir:={tmp_path}'], capture_output=True, text=True)
    assert leftover.stdout.strip() == ''


def test_corrupt_weights_are_named(tmp_path):
    (tmp_path / 'pass.npz').write_bytes(b'\x00' * 100)
    out = il('eval', 'pass', '--weights-dir', str(tmp_path))
    assert out.returncode == 2 and 'pass.npz is corrupt' in out.stderr and 'il train pass' in out.stderr
    assert 'Traceback' not in out.stderr


def test_a_broken_formation_file_stops_the_node_with_its_name(tmp_path):
    doc = json.loads((formations.BUILTIN_DIR / 'half_half.json').read_text())
    doc['home_areas'][4]['radius'] = 'wide'
    (tmp_path / 'half_half.json').write_text(json.dumps(doc))
    out = subprocess.run(python_node('il_individual.node', 'individual', '/left/p1',
                                     {'formations_dir': str(tmp_path), 'policy': 'scripted'}),
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 1
    assert 'half_half.json: home_areas[4].radius' in out.stderr and 'Traceback' not in out.stderr


def test_an_unknown_captain_policy_stops_the_node_clearly():
    out = subprocess.run(python_node('il_team.node', 'captain', '/left', {'policy': 'fixed:nowhere'}),
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "no formation 'nowhere'" in out.stderr and 'Traceback' not in out.stderr


@pytest.mark.parametrize('module, name, params, says', [
    ('il_sim.node', 'sim', {'half_time': 0, 'seed': -1, 'start_delay': 'nan'},
     'sim: bad parameter: seed must be at least 0, got -1; half_time must be at least 1, got 0; '
     'start_delay must be at least 0, got nan'),
    ('il_sim.node', 'sim', {'cycle_period': '.inf', 'start_delay': '.inf', 'half_time': 10 ** 9},
     'sim: bad parameter: cycle_period must be finite, got inf; start_delay must be finite, got inf; '
     'half_time must be at most 100000000, got 1000000000'),
    # a checkpoint in a missing folder: refused at start-up, not killing the match at its first save
    ('il_sim.node', 'sim', {'players_left': 1, 'players_right': 0, 'checkpoint': '/nonexistent/il/game.ckpt'},
     'sim: bad parameter: checkpoint /nonexistent/il/game.ckpt: its folder /nonexistent/il does not exist'),
    ('il_sim.node', 'sim', {'players_left': 1, 'players_right': 0, 'match_id': 'two words'},
     "sim: bad parameter: match_id must be up to 32 letters, digits, - or _, got 'two words'"),
    ('il_individual.node', 'individual', {'input_timeout': '.inf'},
     'il_individual: bad parameter: input_timeout must be a number of seconds > 0, got inf'),
    ('il_sim.node', 'sim', {'cycle_period': 1},            # an int where the parameter is a double
     "sim: bad parameter: Trying to set parameter 'cycle_period' to '1' of type 'INTEGER', expecting type 'DOUBLE'"),
    ('il_skills.node', 'skills', {'unum': 1.5},
     "il_skills: bad parameter: Trying to set parameter 'unum' to '1.5' of type 'DOUBLE'"),
    ('il_team.node', 'captain', {'captain': 0},
     'il_team: bad parameter: captain must be a uniform number in 1..11, got 0'),
    ('il_team.node', 'captain', {'policy': 'fixed:'},      # YAML reads `fixed:` as a map: rcl refuses it
     "il_team: failed to initialize rcl: Couldn't parse parameter override rule: '-p policy:=fixed:'"),
    ('il_sim.node', 'sim', {'mode': 'sync:'},
     "sim: failed to initialize rcl: Couldn't parse parameter override rule: '-p mode:=sync:'"),
])
def test_a_bad_node_parameter_is_one_line_and_exit_code_2(module, name, params, says):
    out = subprocess.run(python_node(module, name, '', params), capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and says in out.stderr, out.stderr
    assert 'Traceback' not in out.stderr


def test_ctrl_c_stops_a_training_with_one_line_and_writes_nothing(tmp_path):
    """SIGINT mid-run (its progress bar under way): exit code 130 and one line saying so, no traceback, and no
    half-made weights, metrics or curve in --out (a training writes them only once it has finished)."""
    out = tmp_path / 'out'
    proc = subprocess.Popen([sys.executable, '-m', 'il_cli.main', 'train', 'anticipate', '--seed', '0',
                             '--out', str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        for line in proc.stderr:               # text mode reads tqdm's '\r'-ended updates as lines
            if '%|' in line:                   # the progress bar is under way
                break
        else:
            pytest.fail('the training ended before it was interrupted')
        os.kill(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert err.strip().splitlines()[-1] == 'il train: interrupted' and 'Traceback' not in err, err
    assert list(out.iterdir()) == []
