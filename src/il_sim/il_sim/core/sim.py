"""The simulator: a batch of worlds, stepped by the physics and judged by the referee, with percepts.

PettingZoo-parallel in spirit: every player acts at once each cycle, every player gets its own percept.
"""
from __future__ import annotations

import contextlib
import copy
import hashlib
import os
import pickle
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from il_msgs_py.contract import PLAY_MODES
from il_msgs_py.messages import BallTruth, GameState, Heard, Percept, PlayerTruth, WorldState

from . import physics, referee, vision
from .params import NoiseConfig, ServerParams
from .state import COUNT, PLAY_MODE, SIDE_NAMES, VIEW_WIDTHS, WorldBatch


CHECKPOINT_FORMAT = 2
_CHECKPOINT_HEADER = f'il_sim checkpoint {CHECKPOINT_FORMAT}\n'.encode()
_DIGEST_BYTES = hashlib.sha256().digest_size


@dataclass
class StepReport:
    """What happened in one cycle, beyond the new state."""

    refused: np.ndarray        # (B, P) int8, physics.REFUSED_REASONS index (0: carried out or none sent)
    kicked: np.ndarray         # (B, P) bool, who kicked the ball
    mode_changed: np.ndarray   # (B,) bool
    goals: np.ndarray          # (B, 2) int32, goals scored this cycle by left and right


class Simulator:
    """B independent worlds of n_left v n_right players. With a seed, everything is deterministic."""

    def __init__(self, batch: int = 1, n_left: int = 11, n_right: int = 11,
                 params: ServerParams | None = None, noise: NoiseConfig | None = None, seed: int = 0):
        self.params = params or ServerParams()
        self.noise = noise or NoiseConfig()
        # physics and vision draw from streams of their own, so whether percepts are computed (a node every
        # cycle, a trainer now and then) never changes how the worlds move
        physics_seed, vision_seed = np.random.SeedSequence(seed).spawn(2)
        self.rng = np.random.default_rng(physics_seed)
        self.vision_rng = np.random.default_rng(vision_seed)
        self.world = WorldBatch.new(batch, n_left, n_right, self.params)
        self.due = np.zeros((batch, n_left + n_right), bool)
        self._heard: dict[tuple[int, int], list[Heard]] = {}

    # -- set-up ------------------------------------------------------------------------------------------
    def copy(self) -> 'Simulator':
        """An independent copy, random generator included: the same future unless the actions differ."""
        return copy.deepcopy(self)

    def set_play_mode(self, mode: str, worlds=slice(None)) -> None:
        """Set the play mode; a goalie holding the ball lets go of it."""
        self.world.play_mode[worlds] = PLAY_MODE[mode]
        self.world.mode_cycles[worlds] = 0
        self.world.goalie_holds[worlds] = -1

    def place_player(self, side: int, unum: int, x: float, y: float, body: float = 0.0,
                     vx: float = 0.0, vy: float = 0.0, worlds=slice(None)) -> None:
        """Put a player exactly where a scenario wants it (global frame); a ValueError for a player that does not
        exist or a value that is not finite."""
        p = self.world.index(side, unum)
        physics.require_finite(x=x, y=y, body=body, vx=vx, vy=vy)
        self.world.pos[worlds, p] = (x, y)
        self.world.vel[worlds, p] = (vx, vy)
        self.world.body[worlds, p] = body
        self.world.neck[worlds, p] = 0.0

    def place_ball(self, x: float, y: float, vx: float = 0.0, vy: float = 0.0, worlds=slice(None)) -> None:
        """Put the ball where a scenario wants it; a ValueError for a value that is not finite."""
        physics.require_finite(x=x, y=y, vx=vx, vy=vy)
        self.world.ball_pos[worlds] = (x, y)
        self.world.ball_vel[worlds] = (vx, vy)

    def save(self, path) -> None:
        """Write the whole simulation (worlds, random generators, what is heard next) to path, atomically:
        a crash while writing leaves the previous checkpoint. The file is a header, the SHA-256 of the pickled
        simulation and the pickle: load() refuses a file whose bytes changed."""
        path = Path(path)
        tmp = path.with_name(path.name + '.tmp')
        payload = pickle.dumps(self, protocol=pickle.HIGHEST_PROTOCOL)
        try:
            with open(tmp, 'wb') as f:
                f.write(_CHECKPOINT_HEADER + hashlib.sha256(payload).digest() + payload)
            os.replace(tmp, path)
        except OSError:
            with contextlib.suppress(OSError):     # a failed write (a full disk) leaves no half-written file
                tmp.unlink()
            raise

    @staticmethod
    def load(path) -> 'Simulator':
        """A simulation saved by save() (a file this simulator wrote: pickle is not for untrusted input). A
        ValueError for any file that is not one, damaged by a single byte or cut short."""
        def refuse(why: str) -> ValueError:
            return ValueError(f'checkpoint {path}: cannot read it ({why})')
        try:
            data = Path(path).read_bytes()
        except OSError as e:
            raise refuse(f'{type(e).__name__}: {e}') from None
        n = len(_CHECKPOINT_HEADER)
        if data[:n] != _CHECKPOINT_HEADER:
            raise refuse(f'not a simulator checkpoint of format {CHECKPOINT_FORMAT}')
        digest, payload = data[n:n + _DIGEST_BYTES], data[n + _DIGEST_BYTES:]
        if hashlib.sha256(payload).digest() != digest:
            raise refuse('damaged: its SHA-256 does not match its contents')
        try:
            sim = pickle.loads(payload)
        except Exception as e:   # intact, yet unpicklable here (classes changed since): that can raise anything
            raise refuse(f'{type(e).__name__}: {e}') from None
        if not isinstance(sim, Simulator):
            raise refuse(f'not a simulator checkpoint of format {CHECKPOINT_FORMAT}')
        return sim

    # -- one cycle ---------------------------------------------------------------------------------------
    def step(self, actions: physics.Actions, says: dict[tuple[int, int], str] | None = None) -> StepReport:
        """Advance every world by one cycle. `says` maps (world, player index) to a message of at most
        say_msg_size characters (longer ones must be refused by the caller, as the server does)."""
        w, p, noise, rng = self.world, self.params, self.noise, self.rng
        score_before = w.score.copy()
        ball_before = w.ball_pos.copy()
        caught_allowed = w.play_mode == PLAY_MODE['play_on']
        actions, malformed = physics.refuse_malformed(actions)
        accel, ball_accel, refused, kicked = physics.apply_commands(
            w, actions, p, noise, rng, referee.kick_allowed(w), referee.move_allowed(w))
        np.copyto(refused, malformed, where=malformed > 0)
        caught = physics.catch(w, actions, p, caught_allowed, refused)
        free = referee.ball_free(w, kicked) & (caught < 0)
        physics.move_objects(w, accel, ball_accel, p, noise, rng, free)
        touched = physics.resolve_collisions(w, p, free)
        physics.update_stamina(w, p)
        changed = referee.referee(w, p, kicked, touched, caught, ball_before, rng)
        self.due = vision.advance_view_phase(w, p)
        self._hear(says or {}, changed)
        return StepReport(refused=refused, kicked=kicked, mode_changed=changed, goals=w.score - score_before)

    def _hear(self, says: dict[tuple[int, int], str], changed: np.ndarray) -> None:
        """Who hears what at the end of this cycle: the referee's play mode changes are heard by all; a
        player's say within audio_cut_dist, at most one message from each team per listener (the nearest
        speaker's), never one's own."""
        w = self.world
        heard: dict[tuple[int, int], list[Heard]] = {}
        for b in np.nonzero(changed)[0]:
            msg = Heard(sender='referee', unum=None, dir=None, message=PLAY_MODES[w.play_mode[b]])
            for q in range(w.n_players):
                heard[(int(b), q)] = [msg]
        side, unum = w.side, w.unum
        for b in sorted({b for b, _ in says}):
            speakers = [(q, m) for (bb, q), m in says.items() if bb == b]
            for q, _ in speakers:
                w.counts[b, q, COUNT['say']] += 1
            rel = w.pos[b][None, :, :] - w.pos[b][:, None, :]     # (listener, speaker, 2)
            dist = np.sqrt((rel ** 2).sum(-1))
            for listener in range(w.n_players):
                face = w.body[b, listener] + w.neck[b, listener]
                for team in (0, 1):
                    cands = [(dist[listener, q], q, m) for q, m in speakers
                             if side[q] == team and q != listener and dist[listener, q] <= self.params.audio_cut_dist]
                    if not cands:
                        continue
                    d, q, m = min(cands)
                    direction = physics.normalize_deg(
                        np.degrees(np.arctan2(rel[listener, q, 1], rel[listener, q, 0])) - face)
                    heard.setdefault((int(b), listener), []).append(Heard(
                        sender=SIDE_NAMES[team], unum=int(unum[q]) if side[q] == side[listener] else None,
                        dir=float(np.rint(direction)), message=m))
        self._heard = heard

    # -- what players and observers get ------------------------------------------------------------------
    def percept_messages(self, b: int = 0) -> list[Percept]:
        """Every player's percept of world b for the cycle just stepped, in player-index order."""
        w = self.world
        visual = vision.compute_visual(w, self.params, self.noise, self.vision_rng, self.due, worlds=[b])
        body = vision.body_sense(w, self.params, worlds=[b])
        return list(vision.percept_messages(w, visual, body, {b: None}, self._heard).values())

    def game_state(self, b: int = 0) -> GameState:
        w = self.world
        return GameState(cycle=int(w.cycle[b]), play_mode=PLAY_MODES[w.play_mode[b]],
                         score_left=int(w.score[b, 0]), score_right=int(w.score[b, 1]), half=int(w.half[b]),
                         team_size_left=w.n_left, team_size_right=w.n_right)

    def world_state(self, b: int = 0) -> WorldState:
        """Ground truth of world b, for logs, rendering and tests; never for players."""
        w = self.world
        # rounded to well below the sensors' resolution: logs stay compact and readable
        r3 = lambda v: round(float(v), 3)  # noqa: E731
        players = tuple(
            PlayerTruth(side=SIDE_NAMES[s], unum=int(u), x=r3(w.pos[b, q, 0]), y=r3(w.pos[b, q, 1]),
                        vx=r3(w.vel[b, q, 0]), vy=r3(w.vel[b, q, 1]), body=round(float(w.body[b, q]), 1),
                        neck=round(float(w.neck[b, q]), 1), stamina=round(float(w.stamina[b, q]), 1),
                        effort=r3(w.effort[b, q]), recovery=r3(w.recovery[b, q]),
                        view_width=VIEW_WIDTHS[w.view_width[b, q]])
            for q, (s, u) in enumerate(zip(w.side, w.unum)))
        ball = BallTruth(x=r3(w.ball_pos[b, 0]), y=r3(w.ball_pos[b, 1]),
                         vx=r3(w.ball_vel[b, 0]), vy=r3(w.ball_vel[b, 1]))
        return WorldState(cycle=int(w.cycle[b]), play_mode=PLAY_MODES[w.play_mode[b]],
                          score_left=int(w.score[b, 0]), score_right=int(w.score[b, 1]), ball=ball, players=players)
