"""Every training Config checks its hyper-parameters as it is made: a value out of its range, a non-finite
number, an unknown choice or two fields out of order stop it with every problem named, before any work."""
import dataclasses
import importlib

import pytest

from il_cli.train import TRAINERS
from il_skills.training.common import ConfigError, Hyperparameters, Interval, hp, number_list, ordered, writable_dir

CONFIGS = {name: importlib.import_module(module).Config for name, module in TRAINERS.items()}


@pytest.mark.parametrize('text, inside, outside', [
    ('[1, inf)', [1, 5, 10 ** 9], [0, -1, 0.5]),
    ('(0, 1)', [1e-9, 0.5, 0.999], [0, 1, -0.1]),
    ('[0, 1]', [0, 1, 0.3], [-1e-9, 1.0001]),
    ('[-52.5, 52.5]', [-52.5, 0, 52.5], [-53, 60]),
])
def test_an_interval_holds_what_its_brackets_say(text, inside, outside):
    iv = Interval.parse(text)
    assert all(v in iv for v in inside)
    assert not any(v in iv for v in outside)


@pytest.mark.parametrize('text', ['1, 2', '[1; 2]', '[a, 2]', ''])
def test_a_malformed_interval_fails_where_the_field_is_declared(text):
    with pytest.raises(ValueError):
        hp(1, 'doc', within=text)


@pytest.mark.parametrize('name', sorted(CONFIGS))
def test_every_config_checks_every_number_it_declares(name):
    cls = CONFIGS[name]
    assert issubclass(cls, Hyperparameters)
    cls()                                               # the defaults are inside their own ranges
    checked = 0
    for f in dataclasses.fields(cls):
        within = f.metadata.get('within')
        if within is None:
            continue
        low = Interval.parse(within).low
        bad = int(low) - 1 if isinstance(f.default, int) else low - 1     # just below the range
        with pytest.raises(ConfigError, match=f'{f.name} \\(--{f.name.replace("_", "-")}\\) must be in'):
            cls(**{f.name: bad})
        checked += 1
    unranged = [f.name for f in dataclasses.fields(cls)
                if type(f.default) in (int, float) and f.metadata.get('within') is None]
    # every number declares its range but the dribble's stopping threshold, a distance of either sign
    assert unranged == (['min_threshold'] if name == 'dribble' else []) and checked > 0


def test_all_problems_are_named_at_once_and_nan_is_refused():
    Config = CONFIGS['dribble-pass']
    with pytest.raises(ConfigError) as e:
        Config(holdout=1.5, support='telepathy', lr=float('nan'), x_min=20.0, x_max=10.0)
    text = str(e.value)
    for part in ('holdout (--holdout) must be in (0, 1), got 1.5', "support (--support) must be one of hold, "
                 "anticipate, got 'telepathy'", 'lr (--lr) must be a finite number, got nan',
                 'x_min (20.0) must not be above x_max (10.0)'):
        assert part in text


def test_relations_between_fields():
    assert CONFIGS['captain'](players=3, captain=3).captain == 3
    with pytest.raises(ConfigError, match=r'captain \(4\) must not be above players \(3\)'):
        CONFIGS['captain'](players=3, captain=4)
    with pytest.raises(ConfigError, match="hidden must be comma-separated ints of at least 1, got '64,x'"):
        CONFIGS['intercept'](hidden='64,x')
    assert CONFIGS['intercept'](candidates='0,5,10').candidates == '0,5,10'    # 0 cycles ahead is a candidate

    @dataclasses.dataclass
    class Pair(Hyperparameters):
        lo: float = hp(0.0, 'low end')
        hi: float = hp(1.0, 'high end')
        sizes: str = hp('8', 'sizes')

        def relations(self):
            return [ordered(self, 'lo', 'hi'), number_list(self, 'sizes')]

    Pair(lo=1.0, hi=1.0)
    with pytest.raises(ConfigError, match=r"lo \(2.0\) must not be above hi \(1.0\); sizes must be"):
        Pair(lo=2.0, sizes='0')


def test_an_output_folder_is_made_and_proven_writable_before_the_run(tmp_path):
    assert writable_dir(tmp_path / 'a' / 'b') == tmp_path / 'a' / 'b' and (tmp_path / 'a' / 'b').is_dir()
    assert list((tmp_path / 'a' / 'b').iterdir()) == []            # the probe leaves nothing behind
    (tmp_path / 'taken').write_text('a file, not a folder')
    with pytest.raises(ConfigError, match=r'out \(--out\): cannot write into .*taken'):
        writable_dir(tmp_path / 'taken')
