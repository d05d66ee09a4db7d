"""Formation files: the built-in three, validation with clear errors, and a user's fourth."""
import json
import shutil

import pytest

from il_individual import formations
from il_msgs_py.messages import MAX_STR_CHARS, TeamStrategy


def test_builtin_formations_cover_eleven_players_and_differ_as_named():
    fs = formations.load_dir()
    assert set(fs) == {'offensive', 'defensive', 'half_half'}
    mean_x = {n: sum(a.x for a in f.areas) / 11 for n, f in fs.items()}
    assert mean_x['defensive'] < mean_x['half_half'] < mean_x['offensive']
    off = sum(a.offensive for a in fs['offensive'].areas)
    de = sum(a.offensive for a in fs['defensive'].areas)
    assert off >= 6 and de == 0
    for f in fs.values():
        assert len(f.areas) == 11 and f.home(1).x < -40     # the goalie stays home


@pytest.mark.parametrize('mutate, where', [
    (lambda d: d.pop('name'), 'name'),
    (lambda d: d['home_areas'].pop(), 'home_areas'),
    (lambda d: d['home_areas'][3].update(radius=-1), 'home_areas[3].radius'),
    (lambda d: d['home_areas'][0].update(x='far'), 'home_areas[0].x'),
    (lambda d: d['home_areas'][5].update(unum=7), 'home_areas[5]'),
    (lambda d: d['home_areas'][2].update(y=99), 'home_areas[2].y'),
    (lambda d: d['home_areas'][3].update(radius=10 ** 400), 'home_areas[3].radius'),    # beyond any float
    (lambda d: d['home_areas'][4].update(x=float('nan')), 'home_areas[4].x'),
])
def test_bad_files_are_refused_naming_the_entry(tmp_path, mutate, where):
    doc = json.loads((formations.BUILTIN_DIR / 'half_half.json').read_text())
    mutate(doc)
    path = tmp_path / 'half_half.json'
    path.write_text(json.dumps(doc))
    with pytest.raises(formations.FormationError, match=str(path)) as e:
        formations.load(path)
    assert where in str(e.value)


def test_a_name_is_refused_when_team_strategies_could_not_carry_it(tmp_path):
    doc = json.loads((formations.BUILTIN_DIR / 'half_half.json').read_text())
    longest, too_long = 'a' * MAX_STR_CHARS, 'a' * (MAX_STR_CHARS + 1)
    for name in (longest, too_long):
        (tmp_path / f'{name}.json').write_text(json.dumps(doc | {'name': name}))
    f = formations.load(tmp_path / f'{longest}.json')
    strategy = TeamStrategy(cycle=1, side='left', formation=f.name, captain=6, decided=0)
    assert TeamStrategy.decode(strategy.to_json()).formation == longest
    with pytest.raises(formations.FormationError, match=f'{too_long}.json: name: longer than {MAX_STR_CHARS}'):
        formations.load(tmp_path / f'{too_long}.json')


def test_not_json_and_wrong_name(tmp_path):
    bad = tmp_path / 'broken.json'
    bad.write_text('{"name": ')
    with pytest.raises(formations.FormationError, match='not valid JSON'):
        formations.load(bad)
    twice = tmp_path / 'twice.json'     # a second "radius" would silently win over the first
    twice.write_text(formations.BUILTIN_DIR.joinpath('offensive.json').read_text().replace(
        '"radius":', '"radius": 1, "radius":', 1).replace('"name": "offensive"', '"name": "twice"'))
    with pytest.raises(formations.FormationError, match='twice.json: not valid JSON: duplicate key radius'):
        formations.load(twice)
    other = tmp_path / 'other.json'
    shutil.copy(formations.BUILTIN_DIR / 'offensive.json', other)
    with pytest.raises(formations.FormationError, match='differs from the file name'):
        formations.load(other)


def test_a_user_adds_a_fourth_formation_as_a_file(tmp_path):
    for f in formations.BUILTIN_DIR.glob('*.json'):
        shutil.copy(f, tmp_path)
    doc = json.loads((formations.BUILTIN_DIR / 'offensive.json').read_text())
    doc['name'] = 'all_out'
    for a in doc['home_areas'][1:]:
        a['x'] = min(a['x'] + 15, 50)
    (tmp_path / 'all_out.json').write_text(json.dumps(doc))
    fs = formations.load_dir(tmp_path)
    assert sorted(fs) == ['all_out', 'defensive', 'half_half', 'offensive']
    assert fs['all_out'].home(3).x > fs['offensive'].home(3).x


def test_two_formations_a_player_would_announce_alike_are_refused_naming_both_files(tmp_path):
    # a say carries the first 9 characters of a name: offensive and offensive_wide would both be 'Foffensive'
    for f in formations.BUILTIN_DIR.glob('*.json'):
        shutil.copy(f, tmp_path)
    doc = json.loads((formations.BUILTIN_DIR / 'offensive.json').read_text())
    (tmp_path / 'offensive_wide.json').write_text(json.dumps(doc | {'name': 'offensive_wide'}))
    with pytest.raises(formations.FormationError) as e:
        formations.load_dir(tmp_path)
    assert str(e.value).startswith(f"{tmp_path / 'offensive.json'} and {tmp_path / 'offensive_wide.json'}: both "
                                   "names start with 'offensive'")
    (tmp_path / 'offensive_wide.json').unlink()
    (tmp_path / 'offensiv2.json').write_text(json.dumps(doc | {'name': 'offensiv2'}))      # its ninth differs
    assert sorted(formations.load_dir(tmp_path)) == ['defensive', 'half_half', 'offensiv2', 'offensive']
