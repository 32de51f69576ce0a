#!/usr/bin/env python3
"""Speed of one weirsph build against another, measured as a ratio.

The two builds' `weirsph bench` runs alternate, and the order is swapped
every round, so both see the same minutes of a shared, noisy machine. The
script prints each round's ns per particle-step and the ratio base/new
(above 1: the new build is faster). At the end it gives, per case and
thread count, the median ratio with its range and the least time of each
build.

    python3 benches/alternate.py --base-commit 2ef7ad9 --new target/release/weirsph \
        --cases weir-paper@80,tank@60 --steps 200 --rounds 6

With `--whole`, each case is a whole run instead (`weirsph run SCENE
--h-over-dx N`, to the scene's end or `--t-end`), and the ratio is that of
the runs' wall times (`wall_s` of `summary.json`); `scene` without `@N`
runs at the scene's own resolution:

    python3 benches/alternate.py --base-commit 2ef7ad9 --whole \
        --cases weir-paper@80,dambreak --threads 2 --rounds 2

With `--side-by-side`, the two builds run at the same time instead, one
thread each, each pinned to a CPU of its own, and the CPUs are swapped
every round: both see the same seconds of the host. On this project's
shared 2-vCPU machine, whose speed drifts 1.2–1.9× within minutes, most
such rounds agreed within a few per cent where alternation's ranged over
0.7–1.9 (session 37), but a build against itself later ranged 0.97–1.53:
each CPU has neighbours of its own on the host, so calibrate with the
same binary as both builds first (docs/BENCHMARKS.md, "How to measure"):

    python3 benches/alternate.py --base-commit 2ef7ad9 --side-by-side \
        --cases weir-paper@40 --steps 300 --from 0.5 --rounds 8

`--base-commit C` builds commit C in a git worktree beside this one
(`target/alternate/C`, release profile) and removes the worktree after the
build; `--base PATH` takes a binary that is already built. The new build
defaults to `target/release/weirsph`. Python 3 only, no packages.

A round that another weirsph process (or another alternation) ran beside
is flagged: it shares the cores, so its ratio is not clean. On Linux the
script looks for them in /proc before each round. Stopped (Ctrl-C or
SIGTERM), it ends the run it started rather than leave it running.
"""

import argparse
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import threading

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def others_running(binaries):
    """The weirsph runs (a program named `weirsph` or one of `binaries`)
    and alternations this script did not start, as (pid, command) pairs,
    from /proc (none found elsewhere)."""
    names = {"weirsph"} | {os.path.basename(b) for b in binaries}
    me, found = os.getpid(), []
    if not os.path.isdir("/proc"):
        return found
    for d in os.listdir("/proc"):
        if not d.isdigit() or int(d) == me:
            continue
        try:
            with open(f"/proc/{d}/cmdline", "rb") as f:
                cmd = [c.decode(errors="replace") for c in f.read().split(b"\0") if c]
        except OSError:
            continue
        parent = parent_of(d)
        if parent is None:
            continue
        first = [os.path.basename(c) for c in cmd[:2]]
        if parent != me and (first[:1] and first[0] in names or "alternate.py" in first):
            found.append((int(d), " ".join(cmd)[:100]))
    return found


def parent_of(pid):
    """The parent pid of process `pid` (a /proc entry's name), or None."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return int(f.read().rsplit(")", 1)[1].split()[1])
    except (OSError, ValueError, IndexError):
        return None


def children():
    """The pids of this script's child processes, from /proc."""
    me = os.getpid()
    pids = os.listdir("/proc") if os.path.isdir("/proc") else []
    return [int(d) for d in pids if d.isdigit() and parent_of(d) == me]


def build_commit(commit):
    """Builds `commit` in a temporary worktree; returns its binary's path."""
    target = os.path.join(ROOT, "target", "alternate", commit)
    binary = os.path.join(target, "release", "weirsph")
    if os.path.exists(binary):
        return binary
    tree = tempfile.mkdtemp(prefix="weirsph-base-")
    subprocess.run(["git", "-C", ROOT, "worktree", "add", "--detach", "-f", tree, commit],
                   check=True, stdout=subprocess.DEVNULL)
    try:
        env = dict(os.environ, CARGO_TARGET_DIR=target)
        subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=tree, env=env, check=True)
    finally:
        subprocess.run(["git", "-C", ROOT, "worktree", "remove", "--force", tree], check=False)
    return binary


def pinned(cpu):
    """A `preexec_fn` that pins the child to `cpu` (None: no pinning)."""
    if cpu is None:
        return None
    return lambda: os.sched_setaffinity(0, {cpu})


def bench(binary, args, out, cpu=None):
    """One `bench` run (on `cpu` alone if given); returns {(case, threads):
    ns per particle-step}."""
    cmd = [binary, "bench", "--cases", args.cases, "--steps", str(args.steps), "--out", out]
    if args.threads:
        cmd += ["--threads", args.threads]
    if args.from_t is not None:
        cmd += ["--from", str(args.from_t)]
    run = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                         preexec_fn=pinned(cpu))
    if run.returncode != 0:
        raise SystemExit(f"{binary} bench failed:\n{run.stderr.strip()}")
    with open(os.path.join(out, "bench.json")) as f:
        rows = json.load(f)["rows"]
    return {(f"{r['scene']}@{r['h_over_dx']:g}", r["threads"]): r["ns_per_particle_step"]
            for r in rows}


def whole(binary, args, out, cpu=None):
    """Whole runs, one per case and thread count (on `cpu` alone if given);
    returns {(case, threads): (wall s, steps)}."""
    got = {}
    threads = args.threads.split(",") if args.threads else [None]
    for case in args.cases.split(","):
        scene, _, n = case.partition("@")
        for t in threads:
            cmd = [binary, "run", scene, "--quiet", "--out", out]
            if n:
                cmd += ["--h-over-dx", n]
            if t:
                cmd += ["--threads", t]
            if args.t_end is not None:
                cmd += ["--t-end", str(args.t_end)]
            run = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                 text=True, preexec_fn=pinned(cpu))
            if run.returncode != 0:
                raise SystemExit(f"{binary} run failed:\n{run.stderr.strip()}")
            with open(os.path.join(out, "summary.json")) as f:
                summary = json.load(f)
            got[(case, summary["threads"])] = (summary["wall_s"], summary["steps"])
    return got


def side_by_side(measure, binaries, order, cpus, args, work):
    """Both builds measured at once, `order[k]` pinned to `cpus[k]`; on a
    stop (Ctrl-C, SIGTERM) both runs are ended too."""
    got, failed = {}, []

    def one(who, cpu):
        try:
            got[who] = measure(binaries[who], args, os.path.join(work, who), cpu)
        except SystemExit as e:
            failed.append(str(e))

    jobs = [threading.Thread(target=one, args=(who, cpus[k]), daemon=True)
            for k, who in enumerate(order)]
    for j in jobs:
        j.start()
    try:
        for j in jobs:
            while j.is_alive():
                j.join(0.5)
    except BaseException:
        for pid in children():
            try:
                os.kill(pid, signal.SIGTERM)
            except OSError:
                pass
        raise
    if failed:
        sys.exit(failed[0])
    return got


def report(args, runs):
    """The per-case table: each build's least time and the median ratio with its range."""
    if args.whole:
        what, unit = "wall s of the whole run", "s"
        time, cells = (lambda v: v[0]), (lambda least, v: f"{least[0]:.2f} | {v[1]}")
        header = "| case | threads | new, least (s) | steps | base, least (s) | steps |"
    else:
        what, unit = "ns per particle-step", "ns"
        time, cells = (lambda v: v), (lambda least, v: f"{least:.0f}")
        header = "| case | threads | new, least (ns) | base, least (ns) |"
    print(f"\n{args.rounds} rounds; ratio = base {unit} / new {unit}, {what}")
    print(header + " ratio, median [range] |")
    print("|---" * (header.count("|") - 1) + "|---|")
    for key in runs["base"][0]:
        if key not in runs["new"][0]:
            continue
        b = [run[key] for run in runs["base"]]
        n = [run[key] for run in runs["new"]]
        ratios = [time(x) / time(y) for x, y in zip(b, n)]
        print(f"| {key[0]} | {key[1]} | {cells(min(n), n[0])} | {cells(min(b), b[0])} | "
              f"{statistics.median(ratios):.2f} [{min(ratios):.2f}–{max(ratios):.2f}] |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    base = ap.add_mutually_exclusive_group(required=True)
    base.add_argument("--base", help="the baseline weirsph binary")
    base.add_argument("--base-commit", help="a commit to build as the baseline")
    ap.add_argument("--new", default=os.path.join(ROOT, "target", "release", "weirsph"),
                    help="the weirsph binary measured against it")
    ap.add_argument("--cases", default="weir-paper@80,tank@60")
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--rounds", type=int, default=6)
    ap.add_argument("--threads", help="thread counts, e.g. 1,2 (bench's default if left out)")
    ap.add_argument("--from", dest="from_t", type=float,
                    help="bench --from T (builds before it lack the flag)")
    ap.add_argument("--whole", action="store_true",
                    help="whole runs (weirsph run) instead of bench's timed steps")
    ap.add_argument("--t-end", type=float, help="with --whole: run --t-end S")
    ap.add_argument("--side-by-side", action="store_true",
                    help="run the two builds at once, 1 thread each, on a CPU each (swapped every round)")
    args = ap.parse_args()
    if args.side_by_side:
        cpus = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else []
        if len(cpus) < 2:
            sys.exit("--side-by-side needs two CPUs (and Linux, for the pinning)")
        if args.threads not in (None, "1"):
            sys.exit("--side-by-side runs 1 thread per build: leave --threads out or give 1")
        args.threads = "1"
    if args.t_end is not None and not args.whole:
        sys.exit("--t-end needs --whole")
    if args.rounds < 1 or args.steps < 1:
        sys.exit("--rounds and --steps must be at least 1")
    base_bin = args.base or build_commit(args.base_commit)
    for b in (base_bin, args.new):
        if not os.access(b, os.X_OK):
            sys.exit(f"not an executable: {b}")
    work = tempfile.mkdtemp(prefix="weirsph-alternate-")
    runs = {"base": [], "new": []}
    # Stopped by SIGTERM, end the run in progress too (subprocess.run
    # kills its child when an exception leaves it).
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    shared = []
    for r in range(args.rounds):
        order = ["base", "new"] if r % 2 == 0 else ["new", "base"]
        beside = others_running([base_bin, args.new])
        if beside:
            shared.append(r + 1)
            print(f"round {r + 1} runs beside other weirsph processes, its ratio is not clean: "
                  + "; ".join(f"pid {pid} {cmd}" for pid, cmd in beside), file=sys.stderr, flush=True)
        got = {}
        measure = whole if args.whole else bench
        binaries = {"base": base_bin, "new": args.new}
        if args.side_by_side:
            got = side_by_side(measure, binaries, order, cpus, args, work)
        else:
            for who in order:
                got[who] = measure(binaries[who], args, os.path.join(work, who))
        for who in ("base", "new"):
            runs[who].append(got[who])
        for key in got["base"]:
            if key in got["new"]:
                b, n = got["base"][key], got["new"][key]
                if args.whole:
                    print(f"round {r + 1} {key[0]} t{key[1]}: base {b[0]:.2f} s ({b[1]} steps), "
                          f"new {n[0]:.2f} s ({n[1]} steps), ratio {b[0] / n[0]:.3f}", flush=True)
                else:
                    print(f"round {r + 1} {key[0]} t{key[1]}: base {b:.0f} ns, new {n:.0f} ns, "
                          f"ratio {b / n:.3f}", flush=True)
    report(args, runs)
    if shared:
        print(f"rounds {', '.join(map(str, shared))} ran beside other weirsph processes")


if __name__ == "__main__":
    main()
