"""Weights folders for the tests of --lower-dir and --<side>-weights: a copy of the shipped stack, an
intercept net that no longer intercepts, and a captain that picks what the shipped one would not."""
import shutil

import numpy as np

from il_individual.training.play import choice_file
from il_skills import nets
from il_skills.skills import LEARNED
from il_team.training.captain import DEFAULT_OUT as CAPTAIN_DIR


def shipped_stack(folder):
    """folder holding a copy of every shipped weights file a team plays (what a retrained stack holds)."""
    folder.mkdir(parents=True, exist_ok=True)
    for name in LEARNED:
        shutil.copyfile(nets.default_path(name), folder / f'{name}.npz')
    shutil.copyfile(choice_file(), folder / 'dribble_pass.npz')
    shutil.copyfile(CAPTAIN_DIR / 'captain.npz', folder / 'captain.npz')
    return folder


def lame_intercept(folder):
    """folder/intercept.npz: an intercept net of the shipped shape whose last layer is zero, one constant
    answer wherever the ball is, so that a player running it no longer intercepts."""
    net = nets.MLP.load(nets.default_path('intercept'), 'intercept')
    net.weights[-1] = np.zeros_like(net.weights[-1])
    net.biases[-1] = np.zeros_like(net.biases[-1])
    net.save(folder / 'intercept.npz')
    return folder / 'intercept.npz'


def contrary_captain(folder):
    """folder/captain.npz: the shipped Q-table negated, so that in every state it picks the formation the
    shipped captain values least."""
    table = nets.QTable.load(CAPTAIN_DIR / 'captain.npz', 'captain')
    nets.QTable(-table.q, table.visits, table.meta).save(folder / 'captain.npz')
    return folder / 'captain.npz'
