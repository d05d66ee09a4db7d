"""Pictures of a match from its log: the field at chosen cycles (PNG) and an animated replay (GIF).

Players are drawn as discs coloured by side with their uniform numbers, the ball in white, the view cone
of one chosen player, and the home areas of the formation the left captain chose.
"""
from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

from il_individual import formations as formation_files
from il_msgs_py.field import FIELD

COLOURS = {'left': '#f4d03f', 'right': '#5dade2'}
VIEW_WIDTH = {'narrow': 45.0, 'normal': 90.0, 'wide': 180.0}


# what every cycle's record holds, and of which JSON type (the rest is optional: the layers' decisions)
RECORD_KEYS = {'cycle': int, 'play_mode': str, 'score_left': int, 'score_right': int, 'ball': dict, 'players': list}
# what il replay and the pictures read of each player: its side, and these of a JSON type (number: a finite one)
PLAYER_KEYS = {'unum': int, 'x': float, 'y': float, 'body': float, 'neck': float, 'view_width': str}


def _finite(value) -> bool:
    """A JSON number a float holds, finite (json reads NaN, Infinity and integers beyond any float)."""
    try:
        return type(value) in (int, float) and math.isfinite(value)
    except OverflowError:
        return False


def _of_type(value, kind: type) -> bool:
    return _finite(value) if kind is float else type(value) is kind


def _layer_records(value, key: str) -> bool:
    """A record's strategy (side -> what its captain said) or decisions ('side/unum' -> what its layers did):
    an object of objects, each one's `key` (formation, skill), where there, a string; absent or null: none."""
    return value is None or isinstance(value, dict) and all(
        isinstance(v, dict) and type(v.get(key, '')) is str for v in value.values())


def _is_record(record) -> bool:
    """A cycle's record of a match log with every field summary(), il replay and draw() read."""
    return (isinstance(record, dict) and all(type(record.get(k)) is t for k, t in RECORD_KEYS.items())
            and all(_finite(record['ball'].get(k)) for k in ('x', 'y'))
            and all(isinstance(p, dict) and p.get('side') in COLOURS
                    and all(_of_type(p.get(k), t) for k, t in PLAYER_KEYS.items()) for p in record['players'])
            and _layer_records(record.get('strategy'), 'formation')
            and _layer_records(record.get('decisions'), 'skill'))


def read_log(path: Path, cycles: set[int] | None = None) -> tuple[list[dict], int]:
    """The records of a match log, and how many lines were not a cycle's record (a last line cut short by a
    crash, a line damaged on disk, even one still JSON: _is_record): those are skipped, and every cycle on
    either side of them kept. Given cycles, only their records are kept, so that a long match's log is never
    held whole to draw a few."""
    records, skipped = [], 0
    with open(path, encoding='utf-8', errors='replace') as f:
        for line in f:
            try:
                record = json.loads(line)
            except json.JSONDecodeError:
                record = None
            if not _is_record(record):
                skipped += 1
            elif cycles is None or record['cycle'] in cycles:
                records.append(record)
    return records, skipped


def snapshot_cycles(first: int, last: int) -> list[int]:
    """The six cycles OUT.png shows unless told others: spread evenly from first to last."""
    return sorted({first + k * (last - first) // 5 for k in range(6)})


# what il match saw of the layers, as it arrived (ROS delivery order): not the simulator's state of the cycle
LAYER_KEYS = ('strategy', 'decisions')


def ground_truth(record: dict) -> dict:
    """A log record's ground truth, play mode and score: the record without the layers' decisions."""
    return {k: v for k, v in record.items() if k not in LAYER_KEYS}


def ground_truth_sha256(records: list[dict]) -> str:
    """One digest of every cycle's ground truth: two matches (two runs, two machines) are the same match,
    cycle for cycle, when their digests are equal."""
    h = hashlib.sha256()
    for r in records:
        h.update(json.dumps(ground_truth(r), sort_keys=True, separators=(',', ':')).encode() + b'\n')
    return h.hexdigest()


def _field(ax) -> None:
    import matplotlib.patches as mp
    hl, hw = FIELD.pitch_length / 2, FIELD.pitch_width / 2
    ax.set_facecolor('#2e7d32')
    kw = dict(color='white', lw=1)
    ax.plot([-hl, hl, hl, -hl, -hl], [-hw, -hw, hw, hw, -hw], **kw)
    ax.plot([0, 0], [-hw, hw], **kw)
    ax.add_patch(mp.Circle((0, 0), FIELD.center_circle_r, fill=False, **kw))
    for sx in (-1, 1):
        x0 = sx * hl
        x1 = sx * (hl - FIELD.penalty_area_length)
        pw = FIELD.penalty_area_width / 2
        ax.plot([x0, x1, x1, x0], [-pw, -pw, pw, pw], **kw)
        gw = FIELD.goal_width / 2
        ax.plot([x0, x0 + sx * 1.5, x0 + sx * 1.5, x0], [-gw, -gw, gw, gw], color='white', lw=2)
    ax.set_xlim(-hl - 6, hl + 6)
    ax.set_ylim(-hw - 6, hw + 6)
    ax.set_aspect('equal')
    ax.set_xticks([])
    ax.set_yticks([])


def draw(ax, record: dict, view: str | None = 'left/1', formations: dict | None = None) -> None:
    """One cycle of a match log on an axis."""
    import matplotlib.patches as mp
    ax.clear()
    _field(ax)
    chosen = (record.get('strategy') or {}).get('left', {}).get('formation')
    if formations and chosen in formations:
        for a in formations[chosen].areas[:sum(p['side'] == 'left' for p in record['players'])]:
            ax.add_patch(mp.Circle((a.x, a.y), a.radius, color=COLOURS['left'], alpha=0.08))
    for p in record['players']:
        key = f"{p['side']}/{p['unum']}"
        if key == view:
            face = p['body'] + p['neck']
            half = VIEW_WIDTH.get(p['view_width'], 90.0) / 2
            ax.add_patch(mp.Wedge((p['x'], p['y']), 40.0, face - half, face + half, color='white', alpha=0.12))
        ax.add_patch(mp.Circle((p['x'], p['y']), 1.0, color=COLOURS[p['side']], ec='black', lw=0.5, zorder=3))
        r = math.radians(p['body'])
        ax.plot([p['x'], p['x'] + 1.6 * math.cos(r)], [p['y'], p['y'] + 1.6 * math.sin(r)], color='black', lw=0.8,
                zorder=4)
        ax.text(p['x'], p['y'], str(p['unum']), fontsize=6, ha='center', va='center', zorder=5)
    b = record['ball']
    ax.add_patch(mp.Circle((b['x'], b['y']), 0.7, color='white', ec='black', lw=0.5, zorder=6))
    ax.set_title(f"cycle {record['cycle']}  {record['play_mode']}  {record['score_left']}:{record['score_right']}"
                 + (f'  (left: {chosen})' if chosen else ''), fontsize=8)


def render(records: list[dict], out: Path, cycles: list[int] | None = None, view: str = 'left/1',
           gif_every: int = 10, gif: bool = True) -> list[Path]:
    """OUT.png: the field at the chosen cycles (default: six spread over the match); OUT.gif (unless not gif):
    the whole match, one frame every gif_every cycles; OUT is `out` with its name as it is (a suffix of it kept:
    pic.v2 gives pic.v2.png). Returns the paths written."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter
    if not records:
        raise ValueError('the log holds no cycle to draw')
    forms = formation_files.load_dir()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    by_cycle = {r['cycle']: r for r in records}
    if not cycles:
        cycles = snapshot_cycles(records[0]['cycle'], records[-1]['cycle'])
    picks = [by_cycle[c] for c in cycles if c in by_cycle]
    cols = min(3, len(picks))
    rows = math.ceil(len(picks) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5 * cols, 3.5 * rows), dpi=100, squeeze=False)
    for ax, rec in zip(axes.flat, picks):
        draw(ax, rec, view, forms)
    for ax in list(axes.flat)[len(picks):]:
        ax.axis('off')
    fig.suptitle(f"left (yellow) attacks the goal on the right, right (blue) the one on the left; shaded: the left "
                 f"team's home areas; white wedge: {view}'s view cone", fontsize=9)
    fig.tight_layout()
    png = out.with_name(out.name + '.png')
    fig.savefig(png)
    plt.close(fig)
    if not gif:
        return [png]
    frames = records[::max(1, gif_every)]
    fig, ax = plt.subplots(figsize=(6, 4), dpi=80)
    anim = FuncAnimation(fig, lambda i: draw(ax, frames[i], view, forms), frames=len(frames))
    gif = out.with_name(out.name + '.gif')
    anim.save(gif, writer=PillowWriter(fps=10))
    plt.close(fig)
    return [png, gif]


def summary(records: list[dict]) -> dict:
    """What happened: cycles, final score, each goal's cycle, play-mode and skill counts per side, and the
    digest of the ground truth."""
    goals, modes, skills = [], {}, {'left': {}, 'right': {}}
    prev = (0, 0)
    for r in records:
        score = (r['score_left'], r['score_right'])
        if score != prev:
            goals.append({'cycle': r['cycle'], 'side': 'left' if score[0] > prev[0] else 'right',
                          'score': f'{score[0]}:{score[1]}'})
            prev = score
        modes[r['play_mode']] = modes.get(r['play_mode'], 0) + 1
        for key, d in (r.get('decisions') or {}).items():
            side = key.split('/')[0]
            if 'skill' in d and side in skills:
                skills[side][d['skill']] = skills[side].get(d['skill'], 0) + 1
    last = records[-1] if records else {'cycle': 0, 'score_left': 0, 'score_right': 0, 'play_mode': '-'}
    return {'cycles': last['cycle'], 'score': [last['score_left'], last['score_right']],
            'final_play_mode': last['play_mode'], 'goals': goals, 'play_modes': modes, 'skills': skills,
            'ground_truth_sha256': ground_truth_sha256(records)}
