"""Weights files that are damaged or say something a net cannot compute with: each is a WeightsError at load
naming the file and `il train <skill>`, never a traceback at load or NaNs and exceptions at play time. The
damaged files are copies of the shipped weights."""
import io
import json
import re
import zipfile
from pathlib import Path

import numpy as np
import pytest

from il_skills import nets
from il_skills.skills import anticipate, dribble, intercept, passing, shoot

SHIPPED = sorted(Path(__file__).resolve().parents[2].glob('src/*/*/weights/*.npz'))


def contents(name: str) -> tuple[dict, dict]:
    """The arrays and the meta of a shipped weights file of il_skills."""
    with np.load(nets.default_path(name)) as z:
        arrays = {k: z[k] for k in z.files}
    return arrays, json.loads(str(arrays.pop('meta')))


def write(path: Path, arrays: dict, meta) -> Path:
    np.savez_compressed(path, meta=np.array(json.dumps(meta)), **arrays)
    return path


def refused(path: Path, name: str, why: str):
    return pytest.raises(nets.WeightsError, match=re.escape(str(path)) + f'.*{why}.*il train {name}')


def with_value(a: np.ndarray, value) -> np.ndarray:
    a = a.astype(np.float64)
    a.flat[0] = value
    return a


MLP_DAMAGE = {   # id: (damage to intercept.npz's arrays and meta, what the error says)
    'meta a JSON list': (lambda a, m: (a, [1, 2]), 'not a JSON object'),
    'strings as weights': (lambda a, m: (a | {'W0': np.array(['a', 'b'])}, m), "<U1 values in 'W0'"),
    'W0 1-D': (lambda a, m: (a | {'W0': a['W0'][:, 0]}, m), r'W0 of shape \(7,\)'),
    'layers a string': (lambda a, m: (a, m | {'layers': '2'}), "'layers' = '2'"),
    'layers a float': (lambda a, m: (a, m | {'layers': 2.0}), "'layers' = 2.0"),
    'a bias too short': (lambda a, m: (a | {'b1': a['b1'][:-1]}, m), r'b1 of shape \(63,\), expected \(64,\)'),
    'layers that do not chain': (lambda a, m: (a | {'W2': a['W2'][:-1]}, m), r'W2 of shape \(63, 21\)'),
    'a layer missing': (lambda a, m: ({k: v for k, v in a.items() if k != 'b2'}, m), "lacks 'b2'"),
    'a weight beyond float32': (lambda a, m: (a | {'W1': with_value(a['W1'], 1e39)}, m), "'W1' that are not finite"),
    'std all zero': (lambda a, m: (a | {'std': np.zeros_like(a['std'])}, m), 'std that is not above 0'),
    'NaN candidates': (lambda a, m: (a, m | {'candidates': [float('nan')] * 21}), r"meta\['candidates'\]"),
    'a 400-digit number': (lambda a, m: (a, m | {'time_scale': 10 ** 400}), r"meta\['time_scale'\]"),
    'an activation not a string': (lambda a, m: (a, m | {'activation': ['tanh']}), r"'activation' = \['tanh'\]"),
}

QTABLE_DAMAGE = {   # id: (damage to anticipate.npz's arrays and meta, what the error says)
    'NaN prior_visits': (lambda a, m: (a, m | {'prior_visits': float('nan')}), r"meta\['prior_visits'\]"),
    'a 1-D table': (lambda a, m: (a | {'q': a['q'][:, 0]}, m), 'shape'),
    'negative visits': (lambda a, m: (a | {'visits': -a['visits']}, m), r'counts \(integers >= 0\)'),
    'actions unlike the table': (lambda a, m: (a, m | {'actions': 5}), "'actions' = 5"),
    'states not an integer': (lambda a, m: (a, m | {'states': 5103.0}), "'states' = 5103.0"),
}


@pytest.mark.parametrize('loader, name, damages, case', [(nets.MLP, 'intercept', MLP_DAMAGE, c) for c in MLP_DAMAGE]
                         + [(nets.QTable, 'anticipate', QTABLE_DAMAGE, c) for c in QTABLE_DAMAGE])
def test_weights_that_cannot_be_computed_with_are_refused_at_load(tmp_path, loader, name, damages, case):
    damage, why = damages[case]
    path = write(tmp_path / f'{name}.npz', *damage(*contents(name)))
    with refused(path, name, why):
        loader.load(path, name)


def xor(data: bytes, at: int, bits: int) -> bytes:
    return data[:at] + bytes([data[at] ^ bits]) + data[at + 1:]


def central_entry(data: bytes, member: str) -> int:
    """Where a member's entry of the zip's central directory starts."""
    i = data.find(b'PK\x01\x02')
    while data[i + 46:i + 46 + int.from_bytes(data[i + 28:i + 30], 'little')] != member.encode():
        i = data.find(b'PK\x01\x02', i + 1)
    return i


def damaged_deflate(data: bytes, member: str) -> bytes:
    """The type bits of the member's first deflate block set to 11 (reserved): one bit flipped in a dynamic
    block (10)."""
    with zipfile.ZipFile(io.BytesIO(data)) as z:
        h = z.getinfo(member).header_offset
    at = h + 30 + int.from_bytes(data[h + 26:h + 28], 'little') + int.from_bytes(data[h + 28:h + 30], 'little')
    return xor(data, at, 0b110 & ~data[at])


def flagged_encrypted(data: bytes, member: str) -> bytes:
    return xor(data, central_entry(data, member) + 8, 0x01)        # bit 0 of the general purpose flags


def unknown_compression(data: bytes, member: str) -> bytes:
    return xor(data, central_entry(data, member) + 10, 0x40)       # deflate (8) becomes method 72


@pytest.mark.parametrize('damage', [damaged_deflate, flagged_encrypted, unknown_compression])
def test_a_damaged_zip_is_refused_as_corrupt(tmp_path, damage):
    path = tmp_path / 'intercept.npz'
    path.write_bytes(damage(nets.default_path('intercept').read_bytes(), 'W1.npy'))
    with refused(path, 'intercept', 'is corrupt'):
        nets.MLP.load(path, 'intercept')


def test_skills_refuse_nan_meta_at_load_not_at_play_time(tmp_path):
    arrays, meta = contents('intercept')
    write(tmp_path / 'intercept.npz', arrays, meta | {'candidates': [float('nan')] * 21})
    with refused(tmp_path / 'intercept.npz', 'intercept', 'candidates'):
        intercept.load(tmp_path)
    arrays, meta = contents('anticipate')
    write(tmp_path / 'anticipate.npz', arrays, meta | {'prior_visits': float('nan')})
    with refused(tmp_path / 'anticipate.npz', 'anticipate', 'prior_visits'):
        anticipate.load(tmp_path)


@pytest.mark.parametrize('change, why', [
    ({'feature_min': [0, 0]}, r"'feature_min' = \[0, 0\], expected a list of 4 items, each a number"),
    ({'feature_max': [1, 2, 'x', 4]}, r"'feature_max'\[2\] = 'x', expected a number"),
    ({'end_speed': 0}, "'end_speed' = 0, expected a number > 0"),
    ({'end_speed': None}, "'end_speed' = None, expected a number > 0"),
])
def test_check_refuses_the_meta_entries_a_user_reads_when_they_do_not_fit(tmp_path, change, why):
    arrays, meta = contents('pass')
    nets.MLP.load(nets.default_path('pass'), 'pass').check('pass', inputs=4, meta=passing.META)   # the shipped fit
    path = write(tmp_path / 'pass.npz', arrays, meta | change)
    net = nets.MLP.load(path, 'pass')
    with refused(path, 'pass', why):
        net.check('pass', inputs=4, meta=passing.META)


SKILLS = {'intercept': intercept, 'shoot': shoot, 'pass': passing, 'dribble': dribble, 'anticipate': anticipate}

UNLIKE_THE_CODE = {   # id: (skill, change to its shipped meta, what the error says)
    'candidates descending': ('intercept', lambda m: {'candidates': m['candidates'][::-1]},
                              r"'candidates' = \[50\.0, 43\.0, .*expected a strictly increasing list"),
    'a candidate twice': ('intercept', lambda m: {'candidates': [0.0] + m['candidates'][:-1]},
                          "'candidates' = .*expected a strictly increasing list"),
    'aims not symmetric': ('shoot', lambda m: {'aims': [float(k) for k in range(9)]},
                           r"'aims' = \[0\.0, 1\.0, .*expected a list symmetric about 0"),
    'features in another order': ('pass', lambda m: {'features': m['features'][::-1]},
                                  r"'features' = \['opponent_dir_from_teammate', .*expected \['teammate_dist', "
                                  r".*the value this code computes with"),
    'another feature': ('intercept', lambda m: {'features': m['features'][:-1] + ['ball_dir']}, "'features' = "),
    'shoot features': ('shoot', lambda m: {'features': m['features'][::-1]}, "'features' = "),
    'other distance bins': ('dribble', lambda m: {'dist_edges': [3.0, 5.0, 8.0, 12.0, 17.0, 26.0]},
                            r"'dist_edges' = \[3\.0, .*expected \[2\.0, 4\.0, .*the value this code computes with"),
    'other goal bins': ('dribble', lambda m: {'goal_edges': [-40.0, -10.0, 10.0, 40.0]}, "'goal_edges' = "),
    'other direction bins': ('dribble', lambda m: {'dir_edges': m['dir_edges'][1:] + [170.0]}, "'dir_edges' = "),
    'actions in another order': ('dribble', lambda m: {'action_directions': m['action_directions'][::-1]},
                                 "'action_directions' = "),
    'another kick': ('dribble', lambda m: {'kick_dist': 3.0}, "'kick_dist' = 3.0, expected 4.0"),
    'right and left swapped': ('anticipate', lambda m: {'action_names': [m['action_names'][i] for i in (0, 1, 3, 2)]},
                               "'action_names' = "),
}


@pytest.mark.parametrize('name', SKILLS)
def test_the_shipped_weights_fit_what_their_skills_check(name):
    assert SKILLS[name].load(nets.WEIGHTS_DIR).name == name


@pytest.mark.parametrize('case', UNLIKE_THE_CODE)
def test_meta_unlike_what_the_skill_reads_its_net_by_is_refused(tmp_path, case):
    """Meta entries that decide how a skill reads its net (the order of its candidates, the symmetry of its aims,
    the bins, actions and features it was made with) and that do not fit the skill's code: refused naming the
    file and the entry, not read with the code's own values to a wrong result."""
    name, change, why = UNLIKE_THE_CODE[case]
    arrays, meta = contents(name)
    write(tmp_path / f'{name}.npz', arrays, meta | change(meta))
    with refused(tmp_path / f'{name}.npz', name, f'has meta {why}'):
        SKILLS[name].load(tmp_path)


def test_check_sizes_and_required_entries():
    net = nets.MLP.load(nets.default_path('intercept'), 'intercept')
    net.check('intercept', inputs=7, outputs=21, output='sigmoid')
    with pytest.raises(nets.WeightsError, match='intercept.npz has 7 inputs and 21 sigmoid outputs, expected 7 '
                                                'inputs and 20 sigmoid outputs; .*il train intercept'):
        net.check('intercept', inputs=7, outputs=20, output='sigmoid')
    with pytest.raises(nets.WeightsError, match="intercept.npz lacks meta 'aims'"):
        net.check('intercept', meta={'aims': nets.Entry(length='outputs', required=True)})
    built = nets.QTable(np.zeros((3, 5), np.float32), np.zeros((3, 5), np.int64), {})    # not from a file
    with pytest.raises(nets.WeightsError, match=r'the dribble policy has a Q-table of shape \(3, 5\), '
                                                r'expected \(280, any\).*il train dribble'):
        built.check('dribble', states=280)


def test_a_figure_that_was_not_measured_is_saved_as_null_and_loads(tmp_path):
    net = nets.MLP.load(nets.default_path('pass'), 'pass')
    net.meta = dict(net.meta, holdout_error=float('nan'))         # trained without a held-out set
    net.save(tmp_path / 'pass.npz')
    assert nets.MLP.load(tmp_path / 'pass.npz', 'pass').meta['holdout_error'] is None


@pytest.mark.parametrize('path', SHIPPED, ids=[p.name for p in SHIPPED])
def test_every_shipped_weights_file_loads(path):
    with np.load(path) as z:
        kind = json.loads(str(z['meta']))['kind']
    loaded = {'mlp': nets.MLP, 'qtable': nets.QTable}[kind].load(path, path.stem)
    assert loaded.path == path
