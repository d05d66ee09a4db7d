"""Metrics and weights' meta name files the same wherever the checkout or the install lies, so that a training
run with the same seed writes the same bytes on any machine; the shipped records name no machine's folders."""
import json
import re
from pathlib import Path

import numpy as np
import pytest

from il_msgs_py.paths import fingerprint, shown
from il_skills import nets
from il_skills.training import passing
from il_skills.training.common import config_json

SRC = Path(__file__).resolve().parents[1] / 'src'
SHIPPED = sorted(SRC.glob('il_*/il_*/weights/*'))
ABSOLUTE = re.compile(r'"(/[^"]*)"|\((/[^ ,)]*)')


def _package(root: Path) -> Path:
    """A copy of a package with a weights folder under `root`, as a second checkout would have it."""
    (root / 'il_demo' / 'sub').mkdir(parents=True)
    (root / 'il_demo' / '__init__.py').write_text('')
    (root / 'il_demo' / 'sub' / '__init__.py').write_text('')
    (root / 'il_demo' / 'sub' / 'weights').mkdir()
    (root / 'il_demo' / 'sub' / 'weights' / 'w.npz').write_bytes(b'the same weights')
    return root / 'il_demo' / 'sub' / 'weights'


def test_a_file_inside_a_package_is_named_from_the_top_package_in_any_checkout(tmp_path):
    one, two = _package(tmp_path / 'a' / 'src'), _package(tmp_path / 'elsewhere')
    assert shown(one / 'w.npz') == shown(two / 'w.npz') == 'il_demo/sub/weights/w.npz'
    assert shown(one) == 'il_demo/sub/weights'
    assert fingerprint(one / 'w.npz') == fingerprint(two / 'w.npz')
    assert re.fullmatch(r'il_demo/sub/weights/w\.npz \(sha256 [0-9a-f]{12}\)', fingerprint(one / 'w.npz'))
    assert shown(nets.WEIGHTS_DIR / 'intercept.npz') == 'il_skills/weights/intercept.npz'


def test_a_file_outside_any_package_is_named_from_the_current_folder_or_in_full(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert shown(tmp_path / 'runs' / 'pass') == 'runs/pass'
    assert shown('runs/pass') == 'runs/pass'
    outside = tmp_path.parent / 'not-under-the-current-folder'
    assert shown(outside) == str(outside.resolve())


def test_a_config_records_its_folders_as_shown(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert config_json(passing.Config())['out'] == 'il_skills/weights'
    assert config_json(passing.Config(out=tmp_path / 'runs'))['out'] == 'runs'


@pytest.mark.parametrize('path', [p for p in SHIPPED if p.suffix in ('.json', '.npz')], ids=lambda p: p.name)
def test_the_shipped_records_name_no_machine_folder(path):
    text = str(np.load(path)['meta']) if path.suffix == '.npz' else path.read_text()
    json.loads(text)
    assert [m for m in ABSOLUTE.findall(text) if any(m)] == []
