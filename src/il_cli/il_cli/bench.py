"""`il bench ...`: speed benchmarks, each printed as a ratio against a baseline measured in the same run."""
from __future__ import annotations

import argparse
import json
import os
import signal
import sys

from il_msgs_py.contract import MAX_PLAYERS

from .main import CliError, int_list_flag, seed_flag
from .match import GROUPS


def add_parser(sub) -> None:
    p = sub.add_parser('bench', help='benchmarks (speed against a baseline measured in the same run)')
    which = p.add_subparsers(dest='bench', required=True, metavar='BENCH')
    s = which.add_parser('sim', help='world-steps/s of the vectorised core against a naive per-world loop')
    s.add_argument('--seconds', type=float, default=1.0, help='measuring time per configuration')
    s.add_argument('--batches', type=int_list_flag, default=None,
                   help='comma-separated batch sizes (default 1,64,1024,4096)')
    s.add_argument('--seed', type=seed_flag, default=0, help='random seed of the worlds and their commands (default 0)')
    s.add_argument('--json', action='store_true', help='print one JSON line {"results": [...]}')
    s.set_defaults(run=run_sim)
    m = which.add_parser('match', help='cycles/s of whole matches as process graphs against real time, latency, memory')
    m.add_argument('--sizes', type=int_list_flag, default=[1, 5, 11],
                   help='players a side to measure (default 1,5,11)')
    m.add_argument('--cycles', type=int, default=300, help='cycles per measured match')
    m.add_argument('--realtime', action='store_true', help='also run the largest size in realtime mode (late commands)')
    m.add_argument('--seed', type=seed_flag, default=0, help='random seed of every measured match (default 0)')
    m.add_argument('--groups', type=group_list_flag, default=['node'], metavar='GROUP,...',
                   help=f"il match --group of each measured match, {'|'.join(GROUPS)}, comma-separated: each size is "
                        "played under each (--repeat times), and each is compared with node's speed (default node)")
    m.add_argument('--repeat', type=int, default=1, metavar='N',
                   help='play every size and group N times, interleaved, each compared with the node run the machine '
                        'ran closest in speed to (its speed changes by up to 2x from minute to minute here; default 1)')
    m.add_argument('--json', action='store_true', help='print one JSON line {"results": [...]}')
    m.set_defaults(run=run_match)
    g = which.add_parser('messaging', help="CPU a message delivery costs between two node processes, against the "
                                           "CPU a cycle can take at 10x real time")
    g.add_argument('--round-trips', type=int, default=3000, help='messages bounced back and forth (default 3000)')
    g.add_argument('--bytes', type=int, default=1900, help='payload of each message (default 1900: the mean '
                                                           'percept of an 11 v 11 match, visual included)')
    g.add_argument('--json', action='store_true', help='print one JSON line of the result')
    g.set_defaults(run=run_messaging)
    d = which.add_parser('decisions', help="a player's individual decision and skill command a cycle, against "
                                          "its world-model update")
    d.add_argument('--players', type=int, default=11, help='players a side (default 11)')
    d.add_argument('--cycles', type=int, default=300, help='cycles played (default 300)')
    d.add_argument('--seed', type=seed_flag, default=0, help='random seed of the match (default 0)')
    d.add_argument('--json', action='store_true', help='print one JSON line of the result')
    d.set_defaults(run=run_decisions)


TARGETS = {(1, False): 2_000_000, (11, False): 100_000, (1, True): 200_000, (11, True): 20_000}


def run_sim(args) -> int:
    from il_sim import bench

    def show(row):
        target = TARGETS.get((row['players_per_side'], row['percepts'])) if row['batch'] == 4096 else None
        print(f"{row['players_per_side']:2d} v {row['players_per_side']:<2d} B={row['batch']:5d} "
              f"{'physics+percepts' if row['percepts'] else 'physics only    '} "
              f"{row['world_steps_per_s']:>13,.0f} world-steps/s  naive {row['naive_world_steps_per_s']:>9,.0f}"
              f"  x{row['ratio']:<8.1f}" + (f"  target {target:,}" if target else ''),
              file=sys.stderr if args.json else sys.stdout, flush=True)

    if (args.batches is not None and min(args.batches, default=0) < 1) or not args.seconds > 0:
        raise CliError(f'sim: --batches must be batch sizes of at least 1 and --seconds above 0, got '
                       f'{args.batches}, {args.seconds}')
    results = bench.run(batches=args.batches or bench.BATCHES, seconds=args.seconds, seed=args.seed, progress=show)
    if args.json:
        print(json.dumps({'results': results}))
    return 0


REAL_TIME = 10.0      # cycles per second of the real soccer server (100 ms a cycle)


def _memory_mb(pid: int) -> tuple[float, float]:
    """(resident, proportional) set size of a process, MB. RSS counts every shared library page the process
    touches in full; PSS divides each shared page among the processes that map it, so PSS summed over a
    match's processes is the memory the match really takes."""
    found = {}
    try:
        for line in open(f'/proc/{pid}/smaps_rollup'):
            key = line.split(':')[0]
            if key in ('Rss', 'Pss'):
                found[key] = int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return found.get('Rss', 0.0), found.get('Pss', 0.0)


def _union_mb(pids) -> float | None:
    """Memory that the processes take together, MB: their distinct resident physical pages, a library page
    they both map counted once (what summing RSS counts twice and PSS splits among every process of the
    match). Read from /proc/<pid>/pagemap, whose page frame numbers only root sees: None otherwise."""
    import numpy as np
    page = os.sysconf('SC_PAGE_SIZE')
    frames = []
    try:
        for pid in pids:
            with open(f'/proc/{pid}/maps') as maps, open(f'/proc/{pid}/pagemap', 'rb') as pagemap:
                for line in maps:
                    start, end = (int(x, 16) for x in line.split()[0].split('-'))
                    if line.rstrip().endswith('[vsyscall]'):
                        continue
                    pagemap.seek(start // page * 8)
                    entries = np.frombuffer(pagemap.read((end - start) // page * 8), dtype=np.uint64)
                    frames.append(entries[(entries >> np.uint64(63)) == 1] & np.uint64((1 << 55) - 1))
    except OSError:
        return None
    distinct = np.unique(np.concatenate(frames)) if frames else np.zeros(0, np.uint64)
    if distinct.size == 0 or not distinct.any():
        return None
    return distinct.size * page / 2 ** 20


def _children(pid: int) -> set[int]:
    """Every process descended from pid (this match's nodes, not another match's running beside it)."""
    from pathlib import Path
    parent = {}
    for d in Path('/proc').iterdir():
        if d.name.isdigit():
            try:
                parent[int(d.name)] = int((d / 'stat').read_text().rsplit(')', 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
    out, todo = set(), [pid]
    while todo:
        p = todo.pop()
        for c, pp in parent.items():
            if pp == p and c not in out:
                out.add(c)
                todo.append(c)
    return out


def _cpu_seconds(pids) -> float:
    """User + system CPU time the processes have used so far, seconds (/proc/<pid>/stat)."""
    tick = os.sysconf('SC_CLK_TCK')
    total = 0
    for pid in pids:
        try:
            fields = open(f'/proc/{pid}/stat').read().rsplit(')', 1)[1].split()
        except OSError:
            continue
        total += int(fields[11]) + int(fields[12])          # utime, stime (fields 14 and 15 of stat)
    return total / tick


def _cpu_seconds_by_kind(pids, kinds: dict[int, str]) -> dict[str, tuple[float, int]]:
    """_cpu_seconds of the processes of each kind, and how many there are. kinds: pid -> kind, of the processes
    known already (il match's), added to here as a node process is first read: its kind is its node name (sim,
    skills, individual, captain), or 'host' for a host of several (il match --group). Kept, because a process
    that has exited and is not yet reaped has no command line left but still has its CPU times. Any other
    process counts as 'other'."""
    out: dict[str, tuple[float, int]] = {}
    for pid in pids:
        if pid not in kinds:
            argv = _cmdline(pid)
            names = [a[len('__node:='):] for a in argv if a.startswith('__node:=')]
            if names:
                kinds[pid] = 'host' if 'il_msgs_py.host' in argv else names[0]
        kind = kinds.get(pid, 'other')
        seconds, count = out.get(kind, (0.0, 0))
        out[kind] = (seconds + _cpu_seconds([pid]), count + 1)
    return out


def _played_window(cpu_at) -> tuple[int, int] | None:
    """The samples (cycle, ...) taken at a match's progress lines that bound its play: the first and the first
    that shows the last cycle, so that start-up and the teardown (which the lines after that one span, at the
    same cycle) are left out. None without two cycles between them."""
    if not cpu_at:
        return None
    last = next(i for i, (c, _) in enumerate(cpu_at) if c == cpu_at[-1][0])
    return (0, last) if cpu_at[last][0] > cpu_at[0][0] else None


def cpu_ms_per_cycle_by_kind(cpu_at) -> dict[str, dict] | None:
    """The CPU a cycle takes, by kind of process ({kind: {'ms', 'processes'}}; their sum is the match's, what a
    match on few cores is bound by), from samples (cycle, {kind: (CPU seconds, processes)}) over the played
    window. None without two cycles."""
    window = _played_window(cpu_at)
    if window is None:
        return None
    (c0, k0), (c1, k1) = (cpu_at[i] for i in window)
    return {k: {'ms': round((s - k0.get(k, (0.0, 0))[0]) / (c1 - c0) * 1e3, 1), 'processes': n}
            for k, (s, n) in sorted(k1.items())}


def machine_seconds() -> tuple[float, float, float]:
    """This machine's CPU time since boot, all cores together, in seconds: (busy, stolen by the hypervisor, in
    all), from /proc/stat's first line."""
    user, nice, system, idle, iowait, irq, softirq, steal = (
        int(f) for f in open('/proc/stat').readline().split()[1:9])
    busy = user + nice + system + irq + softirq
    tick = os.sysconf('SC_CLK_TCK')
    return busy / tick, steal / tick, (busy + idle + iowait + steal) / tick


def reference_loop_ms(repeats: int = 1) -> float:
    """The CPU time a fixed piece of pure-Python work takes (ms, the least of `repeats`): how fast this machine
    runs code now. CPU time, not wall time, so that a match's processes taking turns with it on the cores do not
    count; a virtual machine whose host runs it slower (other tenants on its cores and caches, a CPU quota)
    makes the loop's CPU time grow as it does every process's, with nothing stolen to show for it."""
    import time
    least = float('inf')
    for _ in range(repeats):
        t = time.thread_time()
        sum(i * i for i in range(200_000))
        least = min(least, time.thread_time() - t)
    return round(least * 1e3, 2)


def machine_sample() -> tuple[float, float, float, float]:
    """machine_seconds() and reference_loop_ms(), taken with each of a match's CPU samples."""
    return (*machine_seconds(), reference_loop_ms())


def machine_during(cpu_at, machine_at) -> dict | None:
    """How the machine ran while the match played, over the played window of cpu_at (machine_at: a
    machine_sample() taken with each sample): the shares of all the cores' time 'stolen' by the hypervisor
    (another virtual machine on the same host) and busy 'outside' the match's processes (another job here),
    and the reference loop's median 'loop_ms'. A slow run with neither share and the usual loop was slow in
    the match's own processes. None without two cycles."""
    window = _played_window(cpu_at)
    if window is None:
        return None
    (b0, s0, t0, _), (b1, s1, t1, _) = (machine_at[i] for i in window)
    (_, k0), (_, k1) = (cpu_at[i] for i in window)
    match = sum(s for s, _ in k1.values()) - sum(s for s, _ in k0.values())
    elapsed = max(t1 - t0, 1e-9)
    loops = sorted(m[3] for m in machine_at[window[0]:window[1] + 1])
    return {'stolen': round((s1 - s0) / elapsed, 3), 'outside': round(max(b1 - b0 - match, 0.0) / elapsed, 3),
            'loop_ms': loops[len(loops) // 2]}


def closest_node_run(row: dict, results: list[dict]) -> dict | None:
    """Of the runs so far with a process a node at row's size and mode, the one whose machine ran closest in
    speed to row's (its reference loop; the first such run where a loop is missing): with --repeat, a grouping
    is compared with a node run at the machine's speed of its own, where one was played."""
    same = [r for r in results if (r['players_per_side'], r['mode'], r['group'])
            == (row['players_per_side'], row['mode'], 'node')]
    timed = [r for r in same if r['machine']] if row['machine'] else []
    if timed:
        return min(timed, key=lambda r: abs(r['machine']['loop_ms'] - row['machine']['loop_ms']))
    return same[0] if same else None


def loop_against(row: dict, base: dict) -> float | None:
    """The reference loop's median in one run against another's (over 1: the machine ran slower in `row`)."""
    if not (row['machine'] and base['machine']):
        return None
    return round(row['machine']['loop_ms'] / base['machine']['loop_ms'], 2)


def machine_line(row: dict, start: float) -> str:
    """How the machine ran beside one measured match, its reference loop against the bench's own before its
    first match (`start`, ms)."""
    during = row['machine']
    if during is None:
        return f'machine: the reference loop {start} ms at the start (no cycles played to measure beside)'
    return (f"machine: the reference loop {during['loop_ms']} ms (median while it played; "
            f"x{during['loop_ms'] / start:.2f} the {start} ms at the start), {during['stolen']:.1%} of the cores' "
            f"time stolen by the hypervisor, {during['outside']:.1%} busy outside the match")


def _cmdline(pid: int) -> list[str]:
    """A process's command line; [] once it has exited (or is gone)."""
    try:
        return open(f'/proc/{pid}/cmdline', 'rb').read().decode(errors='replace').split('\0')
    except OSError:
        return []


def _remaps(pid: int) -> dict[str, str]:
    """The name remappings of a node process's command line ('__node', '__ns': their values); {} if none."""
    return dict(a.split(':=', 1) for a in _cmdline(pid) if a.startswith(('__node:=', '__ns:=')))


def group_list_flag(text: str) -> list[str]:
    groups = text.split(',')
    if not all(g in GROUPS for g in groups) or len(set(groups)) < len(groups):
        raise argparse.ArgumentTypeError(f"expected a comma-separated list of {', '.join(GROUPS)}, each once, "
                                         f"got {text!r}")
    return groups


def measure_match(players: int, cycles: int, mode: str = 'sync', memory: bool = False, seed: int = 0,
                  group: str = 'node') -> dict:
    """One `il match --group GROUP` of `cycles` cycles: cycles/s and latency (from the simulator's log); with
    `memory`, also the peak resident memory of each kind of node process, sampled from /proc twice a second
    while it runs.
    The sampling takes CPU from the match (on this 2-core machine 11 v 11 ran 19.3-21.5 cycles/s sampled,
    21.6-24.5 unsampled), so the speed figures come from runs without it."""
    import re
    import shutil
    import subprocess
    import tempfile
    import threading
    import time
    from pathlib import Path
    out_dir = Path(tempfile.mkdtemp(prefix='il-bench-'))     # the match's log and run folder, removed once read
    argv = [sys.executable, '-m', 'il_cli.main', 'match', '--players', str(players), '--cycles', str(cycles),
            '--mode', mode, '--seed', str(seed), '--group', group, '--log', str(out_dir / 'match.jsonl'),
            '--no-pictures']
    # in a session of its own, as il tournament's matches: Ctrl-C or SIGTERM reaches il bench alone, which
    # passes one SIGINT on and waits while il match stops every node it started
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                            start_new_session=True)
    try:
        # at each progress line of the match (every 2 s): (cycle, CPU seconds and processes by kind, for il match
        # and the node processes it started)
        cpu_at: list[tuple[int, dict[str, tuple[float, int]]]] = []
        machine_at: list[tuple[float, float, float, float]] = []      # a machine_sample() with each of those
        kinds = {proc.pid: 'il match'}

        def read_progress():
            for line in proc.stdout:
                found = re.match(r'cycle\s+(\d+)', line)
                if found:
                    nodes = _children(proc.pid)
                    machine = machine_sample()
                    by_kind = _cpu_seconds_by_kind(nodes | {proc.pid}, kinds)
                    machine_at.append(machine)      # first: a cpu_at sample always has its machine_at one
                    cpu_at.append((int(found.group(1)), by_kind))
        reader = threading.Thread(target=read_progress, daemon=True)
        reader.start()
        peak: dict[int, tuple[str, float, float]] = {}       # pid -> kind, peak RSS, peak PSS
        union = None                                         # peak of one player's two processes together
        last_union = 0.0
        while proc.poll() is None:
            time.sleep(0.5)
            if not memory:
                continue
            player = []
            for pid in _children(proc.pid):
                remaps = _remaps(pid)
                kind = remaps.get('__node')
                if kind in ('sim', 'skills', 'individual', 'captain'):
                    rss, pss = _memory_mb(pid)
                    _, top_rss, top_pss = peak.get(pid, ('', 0.0, 0.0))
                    peak[pid] = (kind, max(rss, top_rss), max(pss, top_pss))
                    if kind in ('skills', 'individual') and remaps.get('__ns') == '/left/p1':
                        player.append(pid)
            if len(player) == 2 and time.monotonic() - last_union > 2.0:    # pagemap reads are not free
                last_union = time.monotonic()
                mb = _union_mb(player)
                if mb is not None:
                    union = max(union or 0.0, mb)
        reader.join(timeout=5.0)
        sim_log = (out_dir / 'match.run' / 'logs' / 'sim.log').read_text()
    except KeyboardInterrupt:
        proc.send_signal(signal.SIGINT)
        proc.wait()
        raise
    finally:
        shutil.rmtree(out_dir, ignore_errors=True)
    m = re.search(r'ran (\d+) cycles in ([\d.]+) s: ([\d.]+) cycles/s; percept-to-command latency median '
                  r'([\d.na]+) ms, p99 ([\d.na]+) ms', sim_log)
    late = re.search(r'(\d+) commands, (\d+) late', sim_log)
    rate = float(m.group(3)) if m else 0.0
    row = {'players_per_side': players, 'mode': mode, 'seed': seed, 'group': group,
           'processes': max((sum(n for kind, (_, n) in by_kind.items() if kind != 'il match')
                             for _, by_kind in cpu_at), default=0),
           'cycles_per_s': rate, 'realtime_ratio': round(rate / REAL_TIME, 2),
           'latency_median_ms': float(m.group(4)) if m else None, 'latency_p99_ms': float(m.group(5)) if m else None,
           'late_fraction': round(int(late.group(2)) / max(int(late.group(1)), 1), 4) if late else None,
           'memory_sampled': memory}
    cpu = row['cpu_ms_per_cycle_by_kind'] = cpu_ms_per_cycle_by_kind(cpu_at)
    row['cpu_ms_per_cycle'] = round(sum(v['ms'] for v in cpu.values()), 1) if cpu else None
    # none where no CPU tick fell between the samples (/proc counts in ticks): no bound to tell
    row['cpu_bound_cycles_per_s'] = (round(os.cpu_count() * 1e3 / row['cpu_ms_per_cycle'], 1)
                                     if row['cpu_ms_per_cycle'] else None)
    row['machine'] = machine_during(cpu_at, machine_at)
    if memory:
        by_kind: dict[str, list[tuple[float, float]]] = {}
        for kind, rss, pss in peak.values():
            by_kind.setdefault(kind, []).append((rss, pss))
        row['rss_mb_max'] = {k: round(max(r for r, _ in v), 1) for k, v in by_kind.items()}
        row['pss_mb_max'] = {k: round(max(p for _, p in v), 1) for k, v in by_kind.items()}
        for size in ('rss', 'pss'):
            top = row[f'{size}_mb_max']
            row[f'player_two_processes_{size}_mb'] = round(top.get('skills', 0) + top.get('individual', 0), 1)
        row['player_two_processes_union_mb'] = round(union, 1) if union is not None else None
    return row


def run_match(args) -> int:
    if not args.sizes or not all(1 <= n <= MAX_PLAYERS for n in args.sizes) or args.cycles < 1 or args.repeat < 1:
        raise CliError(f'match: --sizes must be players a side, 1..{MAX_PLAYERS}, and --cycles and --repeat at least '
                       f'1, got {args.sizes}, {args.cycles}, {args.repeat}')
    results = []
    out = sys.stderr if args.json else sys.stdout
    loop_at_start = reference_loop_ms(repeats=5)        # what each run's machine line is against
    runs = [(n, 'sync', g) for n in args.sizes for g in args.groups]
    runs += [(max(args.sizes), 'realtime', g) for g in args.groups if args.realtime]
    for n, mode, group in runs * args.repeat:
        row = measure_match(n, args.cycles, mode, seed=args.seed, group=group)
        base = closest_node_run(row, results) if group != 'node' else None
        row['speed_against_node'] = (round(row['cycles_per_s'] / base['cycles_per_s'], 2)
                                     if base and base['cycles_per_s'] else None)
        row['loop_against_node'] = loop_against(row, base) if row['speed_against_node'] else None
        results.append(row)
        against = [f"x{row['speed_against_node']} --group node's"] if row['speed_against_node'] else []
        if row['loop_against_node'] and not 0.8 <= row['loop_against_node'] <= 1.25:
            against.append(f"its reference loop x{row['loop_against_node']} node's run's: the machine ran at "
                           f"another speed, so this ratio is not the grouping's alone")
        against = f" ({'; '.join(against)})" if against else ''
        print(f"{n:2d} v {n:<2d} {mode:8s} --group {group:6s} {row['processes']:2d} processes  "
              f"{row['cycles_per_s']:7.1f} cycles/s = x{row['realtime_ratio']:<5} real time{against}  latency median "
              f"{row['latency_median_ms']} ms p99 {row['latency_p99_ms']} ms  late {row['late_fraction']}  "
              f"CPU {row['cpu_ms_per_cycle']} ms a cycle (all processes; {os.cpu_count()} cores: at most "
              f"{row['cpu_bound_cycles_per_s']} cycles/s)", file=out, flush=True)
        if row['cpu_ms_per_cycle_by_kind']:
            print('        CPU a cycle by kind: ' + ', '.join(
                f"{kind} {v['ms']} ms ({v['processes']} x {v['ms'] / v['processes']:.2f})"
                for kind, v in row['cpu_ms_per_cycle_by_kind'].items()), file=out, flush=True)
        print('        ' + machine_line(row, loop_at_start), file=out, flush=True)
    n = max(args.sizes)
    row = measure_match(n, args.cycles, 'sync', memory=True, seed=args.seed)
    results.append(row)
    print(f"{n:2d} v {n:<2d} memory   {row['processes']:2d} processes  player's two processes "
          f"RSS {row['player_two_processes_rss_mb']} MB, together {row['player_two_processes_union_mb']} MB "
          f"(PSS {row['player_two_processes_pss_mb']} MB)  peak RSS {row['rss_mb_max']}  "
          f"(a run of its own: {row['cycles_per_s']:.1f} cycles/s while sampled)", file=out, flush=True)
    print('        ' + machine_line(row, loop_at_start), file=out, flush=True)
    if args.json:
        print(json.dumps({'results': results, 'reference_loop_ms_at_start': loop_at_start}))
    return 0


def run_messaging(args) -> int:
    from .bench_messaging import measure
    if args.round_trips < 1 or args.bytes < 0:
        raise CliError('messaging: --round-trips must be at least 1 and --bytes at least 0')
    try:
        row = measure(args.round_trips, args.bytes)
    except RuntimeError as e:
        print(f'il bench messaging: {e}', file=sys.stderr)
        return 1
    # the baseline: what a cycle may cost, all processes together, for 10x real time on this machine's cores
    budget_ms = os.cpu_count() * 1e3 / (10 * REAL_TIME)
    row['cpu_ms_per_cycle_at_10x_real_time'] = budget_ms
    row['deliveries_that_fill_it'] = int(budget_ms * 1e3 / row['cpu_us_per_delivery'])
    print(f"one delivery of {args.bytes} bytes between two node processes: {row['cpu_us_per_delivery']} us of CPU "
          f"(both processes), round trip {row['wall_us_per_round_trip']} us; at 10x real time {os.cpu_count()} "
          f"cores give {budget_ms:.0f} ms of CPU a cycle = {row['deliveries_that_fill_it']} such deliveries "
          f"and nothing else", file=sys.stderr if args.json else sys.stdout, flush=True)
    if args.json:
        print(json.dumps(row))
    return 0


def run_decisions(args) -> int:
    from .bench_decisions import TARGET_MS, measure
    if not 1 <= args.players <= MAX_PLAYERS or args.cycles < 1:
        raise CliError(f'decisions: --players must be 1..{MAX_PLAYERS} and --cycles at least 1')
    out = sys.stderr if args.json else sys.stdout
    result = measure(args.players, args.cycles, args.seed,
                     progress=lambda done, total: print(f'cycle {done}/{total}', file=sys.stderr, flush=True))
    print(f"{args.players} v {args.players}, {args.cycles} cycles, seed {args.seed} (score "
          f"{result['score'][0]}:{result['score'][1]}); per call, against the {result['baseline']}; "
          f"target {TARGET_MS:g} ms", file=out)
    for r in result['rows']:
        print(f"  {r['what']:<37} {r['calls']:6d} calls  median {r['median_us']:7.1f} us  p99 {r['p99_us']:7.1f} us"
              f"  x{r['median_vs_baseline']:<5} p99 {'under' if r['under_target'] else 'OVER'} the target",
              file=out, flush=True)
    if args.json:
        print(json.dumps(result))
    return 0
