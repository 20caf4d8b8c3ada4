#!/usr/bin/env python3
"""Times `eaiw eval` and the official evaluator (eai-eval 1.0.5) on the same
outputs file for each of the 8 pairs, on this machine, in one run, and prints
one table: pair, replies, official s, eaiw cold s, eaiw warm s, ratios, and
whether every number of the official summary equals eaiw's.

- eaiw: the release binary (`cargo build --release` first). Cold: a fresh
  eaiw cache holding only the verified wheel and Fast Downward (no derived
  scene caches, no planner verdicts); warm: the same command again (the best
  of --runs).
- official: the venv `.ci/run` builds (target/eai-eval/venv). VirtualHome
  goal interpretation, action sequencing and subgoal decomposition through
  the `eai-eval` command unchanged; transition modeling in both environments
  through `official_tm.py` here (the official `evaluate_results`, Fast
  Downward placed, pool capped at the core count); BEHAVIOR goal
  interpretation, action sequencing and subgoal decomposition through the
  runners of ../shared/parity/behavior/tools (the official code; action
  sequencing and subgoal decomposition on its symbolic stand-in of iGibson).
- inputs: ../shared/peer-outputs/v2 by default; VirtualHome keeps the scene-1
  replies, in the package form (`27_2`) the official evaluator reads, except
  for subgoal decomposition, whose official scorer wants `scene_1_27_2`.
  --limit N keeps the first N replies of each file (both sides get the same
  file).

usage: tools/bench-vs-official/run.py [--pairs env_task,...] [--limit N] [--runs K]
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "../.."))
HERE = os.path.dirname(os.path.abspath(__file__))
PAIRS = [
    f"{e}_{t}"
    for e in ("virtualhome", "behavior")
    for t in ("goal_interpretation", "action_sequencing", "subgoal_decomposition", "transition_modeling")
]


def cache_dir():
    if os.environ.get("EAIW_DATA"):
        return os.environ["EAIW_DATA"]
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "eaiw")


def prepare(pair, src, limit, work):
    env, task = pair.split("_", 1)
    rows = json.load(open(src))
    if env == "virtualhome":
        kept = []
        for r in rows:
            ident = r["identifier"]
            if ident.startswith("scene_"):
                if not ident.startswith("scene_1_"):
                    continue
                # The official subgoal scorer reads the scene from the
                # identifier itself; the others want the package form.
                if task != "subgoal_decomposition":
                    r = dict(r, identifier=ident[len("scene_1_"):])
            kept.append(r)
        rows = kept
    if limit:
        rows = rows[:limit]
    d = os.path.join(work, "in", env, task)
    os.makedirs(d, exist_ok=True)
    path = os.path.join(d, "bench_outputs.json")
    with open(path, "w") as f:
        json.dump(rows, f)
    return path, len(rows)


def timed(cmd, env=None, cwd=None, log=None):
    start = time.monotonic()
    with open(log or os.devnull, "w") as out:
        r = subprocess.run(cmd, env=env, cwd=cwd, stdout=out, stderr=subprocess.STDOUT)
    took = time.monotonic() - start
    if r.returncode != 0:
        sys.exit(f"failed ({r.returncode}): {' '.join(cmd)}" + (f"; see {log}" if log else ""))
    return took


def leaves(v, path=()):
    if isinstance(v, dict):
        for k, x in v.items():
            yield from leaves(x, path + (k,))
    elif isinstance(v, (int, float)) and not isinstance(v, bool):
        yield path, v


def same_numbers(official_dir, eaiw_json):
    """Compares every number of the official summary (summary.json, or the
    file under summary/ the BEHAVIOR runners write) with eaiw's metric
    at the same key path: "yes", "no: KEY official X eaiw Y", or "–" when
    the official run wrote no summary."""
    found = [os.path.join(d, f) for d, _, files in os.walk(official_dir) for f in files
             if f == "summary.json" or (os.path.basename(d) == "summary" and f.endswith(".json"))]
    if not found:
        return "–"
    official = json.load(open(found[0]))
    mine = json.load(open(eaiw_json))["metrics"]
    compared = 0
    for path, x in leaves(official):
        y = mine
        for k in path:
            y = y.get(k) if isinstance(y, dict) else None
        if y is None:
            continue
        compared += 1
        if abs(float(x) - float(y)) > 1e-6:
            return f"no: {'.'.join(path)} official {x} eaiw {y}"
    return f"yes ({compared} numbers)" if compared else "–"


def official_cmd(pair, venv, work):
    env, task = pair.split("_", 1)
    py = os.path.join(venv, "bin", "python")
    inp, out = os.path.join(work, "in"), os.path.join(work, "official", pair)
    shutil.rmtree(out, ignore_errors=True)
    os.makedirs(out)
    tools = os.path.join(ROOT, "..", "shared", "parity", "behavior", "tools")
    if task == "transition_modeling":
        return [py, os.path.join(HERE, "official_tm.py"), env, inp, out], out
    if env == "virtualhome":
        return [os.path.join(venv, "bin", "eai-eval"), "--dataset", "virtualhome", "--eval-type", task,
                "--mode", "evaluate_results", "--llm-response-path", inp, "--output-dir", out], out
    runner = {"goal_interpretation": "run_official_gi.py", "action_sequencing": "run_symbolic_as.py",
              "subgoal_decomposition": "run_symbolic_sd.py"}[task]
    cmd = [py, os.path.join(tools, runner), os.path.join(inp, env, task), out]
    if task != "goal_interpretation":
        cmd.append(str(os.cpu_count() or 1))
    return cmd, out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pairs", default=",".join(PAIRS))
    ap.add_argument("--limit", type=int, default=0)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--outputs-dir", default=os.path.join(ROOT, "..", "shared", "peer-outputs", "v2"))
    ap.add_argument("--eaiw", default=os.path.join(ROOT, "target", "release", "eaiw"))
    ap.add_argument("--venv", default=os.environ.get("EAIW_EAI_EVAL_VENV", os.path.join(ROOT, "target", "eai-eval", "venv")))
    ap.add_argument("--work", default=os.path.join(ROOT, "target", "bench-vs-official"))
    ap.add_argument("--skip-official", action="store_true", help="time eaiw only")
    a = ap.parse_args()
    a.work = os.path.abspath(a.work)
    for need in (a.eaiw, a.venv, a.outputs_dir):
        if not os.path.exists(need):
            sys.exit(f"missing {need}")
    warm_cache = cache_dir()
    wheel = [f for f in os.listdir(warm_cache) if f.endswith(".whl")]
    if not wheel:
        sys.exit(f"no wheel in {warm_cache}: run `eaiw data fetch` first")
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(os.path.join(a.work, "logs"))
    rows = []
    for pair in a.pairs.split(","):
        env, task = pair.split("_", 1)
        src = os.path.join(a.outputs_dir, f"{pair}_outputs.json")
        path, n = prepare(pair, src, a.limit, a.work)
        cold = os.path.join(a.work, "cache", pair)
        os.makedirs(cold)
        for f in os.listdir(warm_cache):
            if f.endswith(".whl") or f.endswith(".verified") or f == "fd":
                os.symlink(os.path.join(warm_cache, f), os.path.join(cold, f))
        e = dict(os.environ, EAIW_DATA=cold)
        cmd = [a.eaiw, "eval", "--env", env, "--task", task, "--outputs", path]
        log = os.path.join(a.work, "logs", f"{pair}.eaiw")
        t_cold = timed(cmd, env=e, log=log + ".cold")
        t_warm = min(timed(cmd, env=e, log=log + ".warm") for _ in range(max(a.runs, 1)))
        report = log + ".json"
        with open(report, "w") as f:
            subprocess.run(cmd + ["--json"], env=e, stdout=f, stderr=subprocess.DEVNULL, check=True)
        t_off, same = None, "–"
        if not a.skip_official:
            ocmd, out = official_cmd(pair, a.venv, a.work)
            oenv = dict(os.environ, PYTHONHASHSEED="0")
            t_off = timed(ocmd, env=oenv, cwd=out, log=os.path.join(a.work, "logs", f"{pair}.official"))
            same = same_numbers(out, report)
        rows.append((pair, n, t_off, t_cold, t_warm, same))
        print(f"{pair}: {n} replies, official {t_off}, eaiw cold {t_cold:.2f}, warm {t_warm:.2f}", file=sys.stderr, flush=True)
    print("| pair | replies | official s | eaiw cold s | eaiw warm s | official / cold | official / warm | same numbers |")
    print("|---|---|---|---|---|---|---|---|")
    for pair, n, off, cold, warm, same in rows:
        o = f"{off:.2f}" if off is not None else "–"
        rc = f"{off / cold:.1f}×" if off is not None else "–"
        rw = f"{off / warm:.1f}×" if off is not None else "–"
        print(f"| {pair} | {n} | {o} | {cold:.2f} | {warm:.2f} | {rc} | {rw} | {same} |")
    total = sum(r[4] for r in rows)
    print(f"\nall pairs, eaiw warm: {total:.2f} s; machine: {os.cpu_count()} cores; {time.strftime('%Y-%m-%d')}")


if __name__ == "__main__":
    main()
