"""BEHAVIOR subgoal decomposition: seeded replies for the differential corpus.

  python gen_bh_sd.py OUT.jsonl --seed S --per-demo N [--peer FILE] [--parity DIR]

Writes N replies per demo (100 demos), JSONL {"identifier", "llm_output",
"gen"}, deterministic from the seed, demos mixed. Sources: the plans that
../shared/parity/behavior/tools/make_sd_variants.py derives from the human
annotations, a real outputs file (`--peer`) and the subgoal parity inputs
(`--parity`, ../shared/parity/behavior/subgoal_decomposition). Kinds:

- `mutant`: a source plan with 1 to 4 mutations of its lines: dropped,
  duplicated, swapped, inserted (a random literal of a scene object that has
  the state); negations added and removed, `not (a and b)` / `not (a or b)`;
  objects swapped for other objects of the demo, of other demos or for names
  no demo has; lines joined with `and`, `or`, `then`; predicates unknown,
  misspelt or in other case; one argument too many or too few; quantified
  lines and lines naming the agent; truncation and shuffling.
- `random`: 1 to 10 random literals over the demo's objects.
- every reply is rendered as `{"output": [...]}` or with a format slip
  (prose, fence, truncation, `output` not a list, a non-string line, nesting,
  `toggled.on`, an empty reply).
"""
import argparse
import copy
import json
import os
import random
import re
import sys

TOOLS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../../shared/parity/behavior/tools")
UNARY = ["open", "toggledon", "cooked", "sliced", "soaked", "dusty", "stained", "frozen", "burnt",
         "holds_rh", "holds_lh"]
BINARY = ["inside", "ontop", "nextto", "under", "onfloor", "touching"]
ODD = ["teleported", "Open", "HOLDS_RH", "toggled_on", "is_open", "inHandOfRobot", "isInKitchen", "clean",
       "right_grasp", "ontop_x"]
UNKNOWN = ["unicorn.0", "table", "apple.99", "fridge.x", "agent.n.01_1"]
QUANT = ["forall(x, not open(x))", "exists(x, inside(x, y))", "nextto(agent.0, {o})", "forn(2, x, open(x))"]
LIT = re.compile(r"([A-Za-z_]+)\(([^()]*)\)")


def tl(name):
    """The official translate_addressable_obj_into_tl_obj."""
    if "_" not in name:
        return name
    parts = name.replace(".", "_").split("_")
    return "_".join(parts[:-1]) + "." + parts[-1]


class Gen:
    def __init__(self, rng, objects, far):
        self.r = rng
        self.objects = objects
        self.far = far

    def obj(self):
        r = self.r
        x = r.random()
        if x < 0.05:
            return r.choice(UNKNOWN)
        if x < 0.1:
            return r.choice(self.far)
        return r.choice(self.objects)

    def literal(self):
        r = self.r
        if r.random() < 0.55:
            s = f"{r.choice(UNARY)}({self.obj()})"
        else:
            s = f"{r.choice(BINARY)}({self.obj()}, {self.obj()})"
        return ("not " + s) if r.random() < 0.25 else s

    def mutate(self, lines):
        r = self.r
        p = list(lines)
        k = r.randrange(16)
        i = r.randrange(len(p)) if p else 0
        if k == 0 and p:
            del p[i]
        elif k == 1 and p:
            p.insert(i, p[i])
        elif k == 2 and len(p) > 1:
            j = min(len(p) - 1, i + 1) if r.random() < 0.6 else r.randrange(len(p))
            p[i], p[j] = p[j], p[i]
        elif k == 3:
            p.insert(r.randrange(len(p) + 1), self.literal())
        elif k == 4 and p:
            p[i] = p[i][4:] if p[i].startswith("not ") else "not " + p[i]
        elif k == 5 and p:
            m = list(LIT.finditer(p[i]))
            if m:
                g = r.choice(m)
                args = [a.strip() for a in g.group(2).split(",")]
                args[r.randrange(len(args))] = self.obj() if r.random() < 0.5 else r.choice(self.objects)
                p[i] = p[i][: g.start(2)] + ", ".join(args) + p[i][g.end(2):]
        elif k == 6 and len(p) > 1 and i + 1 < len(p):
            op = r.choices([" and ", " or ", " then "], [5, 2, 3])[0]
            p[i: i + 2] = [p[i] + op + p[i + 1]]
        elif k == 7 and len(p) > 1 and i + 1 < len(p):
            op = r.choice([" and ", " or "])
            p[i: i + 2] = [f"not ({p[i]}{op}{p[i + 1]})"]
        elif k == 8 and p:
            m = LIT.search(p[i])
            if m:
                p[i] = p[i][: m.start(1)] + r.choice(ODD) + p[i][m.end(1):]
        elif k == 9 and p:
            m = LIT.search(p[i])
            if m:
                args = [a.strip() for a in m.group(2).split(",")]
                if len(args) > 1 and r.random() < 0.6:
                    args.pop()
                else:
                    args.append(r.choice(self.objects))
                p[i] = p[i][: m.start(2)] + ", ".join(args) + p[i][m.end(2):]
        elif k == 10:
            p.insert(r.randrange(len(p) + 1), r.choice(QUANT).format(o=r.choice(self.objects)))
        elif k == 11:
            p = p[: r.randrange(len(p) + 1)]
        elif k == 12:
            r.shuffle(p)
        elif k == 13 and p:
            m = LIT.search(p[i])
            if m and m.group(1) in ("holds_rh", "holds_lh"):
                p[i] = p[i].replace(m.group(1), "holds_lh" if m.group(1) == "holds_rh" else "holds_rh", 1)
            else:
                p.insert(i, f"holds_{r.choice(['rh', 'lh'])}({r.choice(self.objects)})")
        elif k == 14:
            o = r.choice(self.objects)
            pair = [f"open({o})", f"not open({o})"] if r.random() < 0.5 else [f"toggledon({o})", f"not toggledon({o})"]
            p.insert(r.randrange(len(p) + 1), pair[r.randrange(2)])
        elif k == 15 and p:
            p[i] = r.choice(["", " " + p[i] + " ", p[i].upper(), p[i].replace(", ", ","), p[i].replace(".", "_", 1)])
        return p


def render(r, lines):
    k = r.random()
    if k < 0.75:
        return json.dumps({"output": lines}, indent=r.choice([None, 2]))
    text = json.dumps({"output": lines})
    slip = r.randrange(10)
    if slip == 0:
        return "Here is my plan:\n" + text + "\nDone."
    if slip == 1:
        return "```json\n" + json.dumps({"output": lines}, indent=2) + "\n```"
    if slip == 2:
        return text[: r.randrange(len(text) + 1)]
    if slip == 3:
        return json.dumps({"output": " then ".join(lines)})
    if slip == 4:
        return json.dumps({"output": lines + [r.choice([1, None, ["open(x)"]])]})
    if slip == 5:
        return json.dumps({"plan": {"output": lines}})
    if slip == 6:
        return text.replace("toggledon", "toggled.on")
    if slip == 7:
        return ""
    if slip == 8:
        return json.dumps({"output": lines, "reason": "{see above}"})
    return json.dumps({"Output": lines})


def plan_of(text):
    m = re.search(r"{[^{}]*}", text or "")
    try:
        v = json.loads(m.group(0)) if m else None
    except ValueError:
        return None
    if isinstance(v, dict) and isinstance(v.get("output"), list) and all(isinstance(x, str) for x in v["output"]):
        return v["output"]
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--per-demo", type=int, default=50)
    ap.add_argument("--peer")
    ap.add_argument("--parity")
    ap.add_argument("--tools", default=TOOLS)
    a = ap.parse_args()
    sys.path.insert(0, a.tools)
    import symbolic_igibson

    symbolic_igibson.install()
    import behavior_eval

    root = os.path.dirname(behavior_eval.__file__)
    os.environ["EAI_WHEEL_ROOT"] = os.path.dirname(root)
    import make_sd_variants

    names = json.load(open(os.path.join(root, "data/demo_names.json")))
    scenes = json.load(open(os.path.join(a.tools, "../symbolic_scenes.json")))
    objects = {}
    for d in names:
        objs = set()
        for o in scenes[d]["objects"]:
            for n in [o.get("ig_name")] + list(o.get("sliceable_parts") or []):
                if n:
                    objs.add(tl(n))
        objects[d] = sorted(objs)
    sources = {d: [("gold", make_sd_variants.human_plan(d))] for d in names}
    files = []
    if a.peer:
        files.append(("peer", a.peer))
    if a.parity:
        for v in sorted(x for x in os.listdir(a.parity) if os.path.isdir(os.path.join(a.parity, x, "responses"))):
            for f in sorted(os.listdir(os.path.join(a.parity, v, "responses"))):
                files.append(("parity", os.path.join(a.parity, v, "responses", f)))
    for tag, path in files:
        for e in json.load(open(path)):
            p = plan_of(e.get("llm_output"))
            if p is not None and e["identifier"] in sources:
                sources[e["identifier"]].append((tag, p))
    rng = random.Random(a.seed)
    rows = []
    for d in names:
        far = sorted({o for x in names if x != d for o in objects[x]} - set(objects[d]))
        g = Gen(rng, objects[d], far)
        for _ in range(a.per_demo):
            x = rng.random()
            if x < 0.1:
                lines, gen = [g.literal() for _ in range(rng.randint(1, 10))], "random"
            else:
                tag, lines = sources[d][0] if x < 0.5 else rng.choice(sources[d])
                lines = copy.copy(lines)
                for _ in range(rng.randint(0 if x < 0.15 else 1, 4)):
                    lines = g.mutate(lines)
                gen = f"mutant:{tag}"
            rows.append({"identifier": d, "llm_output": render(rng, lines), "gen": gen})
    random.Random(a.seed).shuffle(rows)
    with open(a.out, "w") as out:
        for row in rows:
            out.write(json.dumps(row) + "\n")


if __name__ == "__main__":
    main()
