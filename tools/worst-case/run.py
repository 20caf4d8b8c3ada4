#!/usr/bin/env python3
"""The worst case per reply, pair by pair: builds hostile but well-formed
replies right at eaiw's limits (src/task/limits.rs) from real replies of
../shared/peer-outputs/v2 (read, never committed), scores each alone with
the release binary (`eaiw eval`, one-entry outputs file) and prints wall time
and peak RSS next to a one-entry run of the real reply (the fixed cost of
loading). Transition modeling runs with --no-planner (the planner's own time
is Fast Downward's, bounded by its time limit).

usage: tools/worst-case/run.py [--eaiw target/release/eaiw] [--repeat 3]
"""
import argparse, json, os, subprocess, sys, tempfile, time

MAX_REPLY = 256 * 1024 - 1024
MAX_SUBGOALS = 100


def fill(items, sep, size, head="", tail=""):
    """Items cycled until the joined text nears `size` bytes."""
    out, n, k = [], len(head) + len(tail), 0
    while True:
        item = items[k % len(items)]
        if n + len(item) + len(sep) > size:
            return head + sep.join(out) + tail
        out.append(item)
        n += len(item) + len(sep)
        k += 1


def vh_as(reply):
    steps = [json.dumps(s) for s in json.loads(reply)]
    yield "cycled plan, 256 KiB", fill(steps, ",", MAX_REPLY, "[", "]")
    walks = [s for s in steps if "WALK" in s] or steps
    yield "WALK ping-pong, 256 KiB", fill(walks, ",", MAX_REPLY, "[", "]")


def subgoals(reply):
    obj = json.loads(reply)
    goals = obj["output"]
    cyc = [goals[k % len(goals)] for k in range(MAX_SUBGOALS)]
    yield f"cycled plan, {MAX_SUBGOALS} subgoals", json.dumps({**obj, "output": cyc})
    conj = " and ".join(goals[k % len(goals)] for k in range(MAX_SUBGOALS))
    yield f"one subgoal of {MAX_SUBGOALS} conjuncts", json.dumps({**obj, "output": [conj]})
    alt = []
    for g in goals:
        if g.startswith("OPEN(") or g.startswith("open("):
            alt = [g, g.replace("OPEN(", "CLOSED(").replace("open(", "not open(")]
            break
    if alt:
        yield f"open/close ping-pong, {MAX_SUBGOALS}", json.dumps(
            {**obj, "output": [alt[k % 2] for k in range(MAX_SUBGOALS)]})


def vh_gi(reply):
    obj = json.loads(reply)
    big = {k: fill([json.dumps(x) for x in v], ",", MAX_REPLY // 3, "[", "]")
           for k, v in obj.items() if isinstance(v, list) and v}
    yield "goal lists, 256 KiB", "{" + ",".join(f"{json.dumps(k)}: {v}" for k, v in big.items()) + "}"


def bh_gi(reply):
    yield from vh_gi(reply)


def bh_as(reply):
    steps = [json.dumps(s) for s in json.loads(reply)]
    yield "cycled plan, 256 KiB", fill(steps, ",", MAX_REPLY, "[", "]")


def tm(reply):
    body = json.loads(reply)["output"]
    yield "action definitions, 256 KiB", json.dumps({"output": fill([body], "\n", MAX_REPLY)})
    depth = 900
    deep = body.replace(":effect (and", ":effect (and " + "(and " * depth + "(open ?obj)" + ")" * depth, 1)
    yield f"effect nested {depth} deep", json.dumps({"output": deep})


PAIRS = {
    "virtualhome_action_sequencing": vh_as,
    "virtualhome_subgoal_decomposition": subgoals,
    "virtualhome_goal_interpretation": vh_gi,
    "virtualhome_transition_modeling": tm,
    "behavior_action_sequencing": bh_as,
    "behavior_subgoal_decomposition": subgoals,
    "behavior_goal_interpretation": bh_gi,
    "behavior_transition_modeling": tm,
}


def measure(eaiw, pair, identifier, reply, repeat, work):
    env, task = pair.split("_", 1)
    path = os.path.join(work, f"{pair}_outputs.json")
    with open(path, "w") as f:
        json.dump([{"identifier": identifier, "llm_output": reply}], f)
    cmd = [eaiw, "eval", "--env", env, "--task", task, "--outputs", path, "--json"]
    if task == "transition_modeling":
        cmd.append("--no-planner")
    best, rss = None, 0
    for _ in range(repeat):
        t0 = time.perf_counter()
        p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        err = p.stderr.read()
        _, status, usage = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t0
        code = os.waitstatus_to_exitcode(status)
        if code not in (0, 1):
            sys.exit(f"{pair}: eaiw eval exited {code}: {err[-500:].decode(errors='replace')}")
        rss = max(rss, usage.ru_maxrss)  # KiB, this process's peak
        best = wall if best is None else min(best, wall)
    return best, rss


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--eaiw", default="target/release/eaiw")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--shared", default=os.environ.get("EAIW_SHARED_DIR", "../shared"))
    a = ap.parse_args()
    print(f"{'pair':36} {'reply':38} {'bytes':>7} {'wall s':>7} {'peak MB':>8}")
    with tempfile.TemporaryDirectory() as work:
        for pair, gen in PAIRS.items():
            rows = json.load(open(f"{a.shared}/peer-outputs/v2/{pair}_outputs.json"))
            # a reply of an instance with public ground truth (VirtualHome: scene 1)
            row = next(r for r in rows if r["llm_output"]
                       and (not pair.startswith("virtualhome") or r["identifier"].startswith("scene_1_")))
            cases = [("the real reply", row["llm_output"])] + list(gen(row["llm_output"]))
            for name, reply in cases:
                wall, rss = measure(a.eaiw, pair, row["identifier"], reply, a.repeat, work)
                print(f"{pair:36} {name:38} {len(reply):7} {wall:7.3f} {rss / 1024:8.1f}", flush=True)


if __name__ == "__main__":
    main()
