"""Checkpoints: a saved simulation comes back whole, and a damaged file is refused, never half-loaded."""
import numpy as np
import pytest

from il_sim.core.physics import DASH, Actions
from il_sim.core.sim import Simulator


def saved(tmp_path):
    sim = Simulator(batch=1, n_left=2, n_right=2, seed=4)
    sim.set_play_mode('play_on')
    a = Actions.idle(1, 4)
    a.kind[:], a.arg1[:] = DASH, 60.0
    for _ in range(5):
        sim.step(a)
    path = tmp_path / 'game.ckpt'
    sim.save(path)
    return sim, path


def test_a_checkpoint_comes_back_whole(tmp_path):
    sim, path = saved(tmp_path)
    back = Simulator.load(path)
    assert np.array_equal(back.world.pos, sim.world.pos) and back.rng.random() == sim.rng.random()
    assert [p.name for p in tmp_path.iterdir()] == ['game.ckpt']      # no temporary file left


def test_a_checkpoint_with_one_byte_flipped_is_refused(tmp_path):
    """Every flip tried, in the header, the digest or the pickle, is refused with the clear ValueError (a
    flipped pickle used to load about 40% of the time, or to escape as TypeError, KeyError, MemoryError)."""
    _, path = saved(tmp_path)
    data = path.read_bytes()
    bad = tmp_path / 'bad.ckpt'
    for i in sorted({*range(64), *np.linspace(64, len(data) - 1, 300).astype(int).tolist()}):
        flipped = bytearray(data)
        flipped[i] ^= 0x01
        bad.write_bytes(bytes(flipped))
        with pytest.raises(ValueError, match='cannot read it'):
            Simulator.load(bad)
    bad.write_bytes(data[:-1])                                        # cut short
    with pytest.raises(ValueError, match='cannot read it'):
        Simulator.load(bad)
