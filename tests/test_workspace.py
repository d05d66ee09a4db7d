"""Workspace sanity: package metadata is consistent and `colcon build` installs what `ros2 run` needs."""

import ast
import configparser
import os
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from importlib import metadata
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
SRC = REPO / 'src'
SKIP_DIRS = {'build', 'install', 'log', '__pycache__'}


def find_packages(root=SRC):
    """Package dirs under root, found like colcon does: a dir with package.xml (not descended into)."""
    found = []
    for dirpath, dirnames, filenames in os.walk(root):
        if 'COLCON_IGNORE' in filenames:
            dirnames[:] = []
            continue
        if 'package.xml' in filenames:
            found.append(Path(dirpath))
            dirnames[:] = []
            continue
        dirnames[:] = sorted(
            d for d in dirnames
            if d not in SKIP_DIRS and not d.startswith('.') and not d.endswith('.egg-info'))
    return sorted(found)


PACKAGES = find_packages()


def xml_name(pkg_dir):
    return ET.parse(pkg_dir / 'package.xml').getroot().findtext('name').strip()


def _setup_call(tree):
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, 'id', getattr(node.func, 'attr', None)) == 'setup':
            return node
    raise AssertionError('no setup(...) call')


def _constants(tree):
    """Top-level `NAME = 'literal'` assignments (e.g. package_name), to resolve setup(name=package_name)."""
    consts = {}
    for node in tree.body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name):
            try:
                consts[node.targets[0].id] = ast.literal_eval(node.value)
            except ValueError:
                pass
    return consts


def _value(node, consts):
    if isinstance(node, ast.Name) and node.id in consts:
        return consts[node.id]
    return ast.literal_eval(node)


def setup_info(pkg_dir):
    """(name, [console_scripts names]) declared by the package's setup.py, read statically."""
    text = (pkg_dir / 'setup.py').read_text()
    tree = ast.parse(text)
    consts = _constants(tree)
    kwargs = {kw.arg: kw.value for kw in _setup_call(tree).keywords if kw.arg}
    name = _value(kwargs['name'], consts)
    scripts = []
    if 'entry_points' in kwargs:
        try:
            eps = _value(kwargs['entry_points'], consts)
            specs = eps.get('console_scripts', [])
        except ValueError:  # not a plain literal: fall back to the 'name = module:func' strings
            specs = re.findall(r"""['"]([^'"=\s]+\s*=\s*[\w.]+:[\w.]+)['"]""", text)
        scripts = [spec.split('=', 1)[0].strip() for spec in specs]
    return name, scripts


def test_packages_found():
    assert PACKAGES, f'no package.xml under {SRC}'


@pytest.mark.parametrize('pkg_dir', PACKAGES, ids=lambda p: p.name)
def test_package_names_consistent(pkg_dir):
    name, _ = setup_info(pkg_dir)
    assert xml_name(pkg_dir) == pkg_dir.name, 'package.xml <name> must match the directory name'
    assert name == pkg_dir.name, 'setup.py name must match the directory name'
    assert (pkg_dir / 'resource' / pkg_dir.name).is_file(), 'ament index marker resource/<pkg> missing'
    assert ET.parse(pkg_dir / 'package.xml').getroot().get('format') == '3'


@pytest.mark.parametrize('pkg_dir', PACKAGES, ids=lambda p: p.name)
def test_setup_cfg_installs_scripts_to_lib_pkg(pkg_dir):
    # `ros2 run <pkg> <exe>` looks in <prefix>/lib/<pkg>/, not <prefix>/bin.
    cfg = configparser.ConfigParser(interpolation=None)
    cfg.read(pkg_dir / 'setup.cfg')
    assert cfg.get('install', 'install_scripts') == f'$base/lib/{pkg_dir.name}'
    assert cfg.get('develop', 'script_dir') == f'$base/lib/{pkg_dir.name}'


PIN = re.compile(r'^(?P<name>[A-Za-z0-9][A-Za-z0-9._-]*)(\[[A-Za-z0-9._,-]+\])?==(?P<version>[A-Za-z0-9.+!_-]+)$')


def requirement_lines():
    for raw in (REPO / 'requirements.txt').read_text().splitlines():
        line = raw.split(' #', 1)[0].strip()
        if line and not line.startswith('#'):
            yield line


def test_requirements_pinned():
    lines = list(requirement_lines())
    assert lines, 'requirements.txt is empty'
    bad = [line for line in lines if not PIN.match(line)]
    assert not bad, f'requirements.txt lines not pinned as name==version: {bad}'


def test_requirements_match_installed():
    """The venv running the tests has exactly the pinned versions (`./run setup` installs them)."""
    wrong = []
    for line in requirement_lines():
        m = PIN.match(line)
        if not m:
            continue
        try:
            have = metadata.version(m['name'])
        except metadata.PackageNotFoundError:
            wrong.append(f'{line} (not installed)')
            continue
        # a pin without a local label (torch==2.13.0) matches a local build (2.13.0+cpu), as in pip
        want = m['version']
        if have != want and ('+' in want or have.split('+', 1)[0] != want):
            wrong.append(f'{line} (installed {have})')
    assert not wrong, f'installed versions differ from requirements.txt: {wrong}'


def _colcon():
    exe = Path(sys.executable).parent / 'colcon'
    if exe.exists():
        return str(exe)
    found = shutil.which('colcon')
    if not found:
        pytest.skip('colcon not installed')
    return found


@pytest.mark.slow
def test_colcon_build_installs_packages(tmp_path):
    build, install, log = tmp_path / 'build', tmp_path / 'install', tmp_path / 'log'
    env = dict(os.environ)
    env.update(
        ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
        RMW_IMPLEMENTATION=env.get('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp'),
        COLCON_HOME=str(tmp_path / 'colcon_home'),  # ignore the user's ~/.colcon defaults
        PYTHONDONTWRITEBYTECODE='1',
    )
    env.setdefault('ROS_DOMAIN_ID', str(os.getpid() % 100 + 1))
    cmd = [
        _colcon(), '--log-base', str(log), 'build',
        '--base-paths', str(SRC),
        '--build-base', str(build), '--install-base', str(install),
        '--event-handlers', 'console_cohesion-', 'console_start_end-', 'status-',
        'summary-',
    ]
    proc = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True, timeout=280)
    assert proc.returncode == 0, (
        f'colcon build failed ({proc.returncode}):\n{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}')

    problems = []
    for pkg_dir in PACKAGES:
        pkg = pkg_dir.name
        marker = install / pkg / 'share' / 'ament_index' / 'resource_index' / 'packages' / pkg
        if not marker.is_file():
            problems.append(f'{pkg}: ament index marker missing: {marker}')
        _, scripts = setup_info(pkg_dir)
        for script in scripts:
            exe = install / pkg / 'lib' / pkg / script
            if not (exe.is_file() and os.access(exe, os.X_OK)):
                problems.append(f'{pkg}: console script {script!r} not installed as executable {exe}')
    assert not problems, '\n'.join(problems)


def test_run_takes_a_domain_no_process_here_is_on_unless_one_is_given():
    # every domain of 1..100 but one held (by this test, or by whoever is on it already): ./run must pick that one
    import socket

    from il_msgs_py import contract
    free = [d for d in range(1, 101) if not contract.domain_in_use(d)]
    assert free, 'every domain of 1..100 is in use on this host'
    target = free[len(free) // 2]
    holders = []
    try:
        for d in free:
            if d != target:
                holders.append(socket.socket(socket.AF_INET, socket.SOCK_DGRAM))
                holders[-1].bind(('127.0.0.1', contract.discovery_port(d, 0)))
        env = {k: v for k, v in os.environ.items() if k != 'ROS_DOMAIN_ID'}
        picked = subprocess.run([str(REPO / 'run'), 'il', '--help'], env=env, capture_output=True, text=True,
                                timeout=120)
        given = subprocess.run([str(REPO / 'run'), 'il', '--help'], env=dict(env, ROS_DOMAIN_ID=str(free[0])),
                               capture_output=True, text=True, timeout=120)
    finally:
        for h in holders:
            h.close()
    assert picked.returncode == 0 and f'ROS_DOMAIN_ID={target} (the first free one from' in picked.stderr, \
        picked.stderr
    assert given.returncode == 0 and f'ROS_DOMAIN_ID={free[0]} (inherited)' in given.stderr, given.stderr
