"""Application-level authentication of commands: only a player's own nodes may move that player.

The rmw here has no DDS-Security, so each player gets a secret key (a file only its processes can read) and
every command carries a tag: HMAC-SHA256 over the player's name and the command's canonical JSON (which
includes its cycle and writes every other number as a float, as the simulator decodes it, so that 60 and
60.0 sign alike). The simulator, holding every player's key, drops commands whose tag is missing or wrong,
and replays (a command for a cycle not newer than the player's last accepted one). No ROS import.
"""
from __future__ import annotations

import hashlib
import hmac
import os
import secrets
import stat
from dataclasses import fields, replace
from pathlib import Path

from .messages import Command

KEY_BYTES = 32


class KeyFileError(ValueError):
    """A key file that is missing, unreadable or readable by others."""


def key_path(directory: Path, side: str, unum: int) -> Path:
    return Path(directory) / f'{side}-p{unum}.key'


def write_keys(directory: Path, players) -> dict:
    """A fresh random key per (side, unum), each in a file of mode 0600 in a directory of mode 0700."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    os.chmod(directory, 0o700)
    paths = {}
    for side, unum in players:
        path = key_path(directory, side, unum)
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        with os.fdopen(fd, 'w') as f:
            f.write(secrets.token_hex(KEY_BYTES) + '\n')
        os.chmod(path, 0o600)
        paths[(side, unum)] = path
    return paths


def load_key(path: Path) -> bytes:
    """The key in a file; refused when others than its owner may read it."""
    path = Path(path)
    try:
        mode = path.stat().st_mode
        raw = path.read_bytes()
    except OSError as e:
        raise KeyFileError(f'key file {path}: {e.strerror}') from None
    if mode & (stat.S_IRWXG | stat.S_IRWXO):
        raise KeyFileError(f'key file {path} is readable by others (mode {oct(mode & 0o777)}); it must be 0600')
    try:
        key = bytes.fromhex(raw.decode('ascii').strip())      # a UnicodeDecodeError is a ValueError too
    except ValueError:
        raise KeyFileError(f'key file {path} does not hold a hex key') from None
    if len(key) < 16:
        raise KeyFileError(f'key file {path}: the key is too short ({len(key)} bytes)')
    return key


def _canonical(command: Command) -> bytes:
    """The command's JSON without its tag, every number but the cycle as a float: the decoder makes each a
    float, so a sender's Turn(60) and the Turn(60.0) the simulator decodes from it have the same text."""
    body = command.body
    if body is not None:
        body = replace(body, **{f.name: float(getattr(body, f.name)) for f in fields(body)})
    turn_neck = None if command.turn_neck is None else float(command.turn_neck)
    return replace(command, body=body, turn_neck=turn_neck, tag=None).to_json().encode()


def _digest(key: bytes, side: str, unum: int, command: Command) -> str:
    return hmac.new(key, f'{side}/{unum}/'.encode() + _canonical(command), hashlib.sha256).hexdigest()


def sign(key: bytes, side: str, unum: int, command: Command) -> Command:
    """The command with its tag."""
    return replace(command, tag=_digest(key, side, unum, command))


def check(key: bytes, side: str, unum: int, command: Command) -> str | None:
    """None when the tag is right, else why not ('missing_tag' or 'bad_tag')."""
    if command.tag is None:
        return 'missing_tag'
    return None if hmac.compare_digest(command.tag, _digest(key, side, unum, command)) else 'bad_tag'
