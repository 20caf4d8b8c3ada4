"""VirtualHome subgoal decomposition: seeded replies for the differential corpus.

  python gen_vh_sd.py OUT.jsonl --seed S --per-instance N [--syntax-per-instance K] [--peer FILE] [--parity DIR]

Writes N replies for each of the 338 dev instances (the identifiers of the
parity corpus's `gt_program` input, one per official prompt), JSONL
{"identifier", "llm_output", "gen"}, deterministic from the seed, the
replies of an instance together (instances in a shuffled order). Sources:
the gold program translated to subgoal lines and the goal conditions as
lines (the two translations of ../shared/parity/virtualhome/tools/gen_sg.py),
a real outputs file (`--peer`) and every reply of the subgoal parity inputs
(`--parity`, ../shared/parity/virtualhome/subgoal_decomposition). Kinds:

- `mutant`: a source plan with 0 to 4 mutations of its lines: dropped,
  duplicated, swapped, inserted (a random literal over the instance's
  relevant objects or any object of its scene), shuffled, truncated;
  negations added and removed, `not (a and b)`; objects swapped for relevant
  ones, for other objects of the scene, for a wrong id, a name without an id
  or an object no scene has; arguments reversed; lines joined with `and`,
  `or` (equal or differing alternatives), `then`; state, relation and
  action names changed to other vocabulary names, to VirtualHome's own
  names (`CLOSE`, `ON` for a relation), to lower case or to unknown ones;
  one argument too many or too few; quantified lines; `SLEEP` / `WAKEUP` /
  `STANDUP` bare.
- `random`: 1 to 10 random literals over the instance's objects.
- `syntax` (`--syntax-per-instance`, after the others, from a random stream
  of their own): a short source plan with one or two lines rewritten to probe
  the official TL grammar: connectives without spaces or in other case,
  parentheses (unbalanced too), `not(...)` / `notX` / `not not not`,
  arguments with leading zeros, huge ids, hyphens, spaces around the dot, a
  second dot, keywords as names, quantifiers (well and badly formed), empty
  argument lists, list numbering and trailing punctuation, non-ASCII spaces,
  brackets and dots, bare and called `SLEEP` / `WAKEUP` / `STANDUP`.
- every reply is rendered as the prompt's JSON or with a format slip (prose,
  fence, truncation, `output` not a list, a non-string line, a missing or
  misspelt key, nested braces, lines only, an empty reply).

The runtime check of the official code searches every combination of the
alternatives of its subgoals (INSIDE and CLEAN give two action lists, sitting
or lying on something two), with no bound; a plan with more than 6 such
subgoals or more than 24 primitives is mutated again (its search would take
hours, and eaiw stops at 1,000 search nodes).
"""
import argparse
import copy
import json
import os
import random
import re

TOOLS = os.path.dirname(os.path.abspath(__file__))
PARITY = os.path.join(TOOLS, "../../../shared/parity/virtualhome/subgoal_decomposition")
STATES = ["CLOSED", "OPEN", "ON", "OFF", "PLUGGED_IN", "PLUGGED_OUT", "CLEAN", "DIRTY", "SITTING", "LYING"]
PROPERTIES = ["GRABBABLE", "CAN_OPEN", "HAS_SWITCH", "SITTABLE", "EATABLE", "CONTAINERS", "SURFACES"]
RELATIONS = ["ONTOP", "INSIDE", "NEXT_TO", "FACING", "HOLDS_RH", "HOLDS_LH", "BETWEEN"]
ACTIONS = ["DRINK", "EAT", "CUT", "TOUCH", "LOOKAT", "WATCH", "READ", "TYPE", "PUSH", "PULL", "MOVE", "SQUEEZE",
           "RINSE", "SCRUB", "WASH", "WIPE", "GRAB", "SWITCHOFF"]
ODD = ["CLOSE", "SWITCHON", "PUTBACK", "is_open", "open", "next_to", "Ontop", "TELEPORT", "HOLDS", "SIT",
       "INSIDE_ROOM", "ON_CHAR", "WALK", "FIND", "PLUGIN"]
STATE_TL = {s: s for s in STATES}
REL_TL = {"ON": "ONTOP", "INSIDE": "INSIDE", "CLOSE": "NEXT_TO", "FACING": "FACING", "HOLDS_RH": "HOLDS_RH",
          "HOLDS_LH": "HOLDS_LH"}
ACTION_PRIMS = {"LOOKAT", "WATCH", "TOUCH", "TYPE", "DRINK", "READ", "EAT", "CUT", "PUSH", "PULL", "MOVE",
                "SQUEEZE", "RINSE", "SCRUB", "WASH", "WIPE", "GRAB", "SWITCHOFF"}
LIT = re.compile(r"(\w+)\(([^()]*)\)")


class Instance:
    def __init__(self, pkg, fid, entry):
        data = os.path.join(pkg, "dataset", "programs_processed_precond_nograb_morepreconds")
        g = json.load(open(os.path.join(
            data, "init_and_final_graphs/TrimmedTestScene1_graph/results_intentions_march-13-18", f"file{fid}.json")))
        self.i2n = {}
        for n in g["init_graph"]["nodes"] + g["final_graph"]["nodes"]:
            self.i2n.setdefault(n["id"], n["class_name"])
        self.rooms = {n["id"] for n in g["init_graph"]["nodes"] if n["category"] == "Rooms"}
        self.char = next((i for i, n in self.i2n.items() if n == "character"), 65)
        self.program = []
        path = os.path.join(data, "executable_programs/TrimmedTestScene1_graph/results_intentions_march-13-18",
                            f"file{fid}.txt")
        for line in open(path):
            if line.startswith("["):
                a = re.match(r"\[(\w+)\]", line).group(1).upper()
                objs = [(n, int(i.split(".")[-1])) for n, i in re.findall(r"<([^>]+)>\s*\(([^)]+)\)", line)]
                self.program.append((a, objs))
        self.entry = entry
        rel = {i for _, objs in self.program for _, i in objs}
        for goal in entry["vh_goal"]["goal"]:
            rel |= {goal.get(k) for k in ("id", "from_id", "to_id")} - {None}
        self.relevant = sorted(self.obj(i) for i in rel if i in self.i2n)
        self.everything = sorted(self.obj(i) for i in self.i2n)
        self.room_objs = sorted(self.obj(i) for i in self.rooms if i in self.i2n)

    def obj(self, i):
        return f"{self.i2n[i]}.{i}"

    def program_lines(self):
        """gen_sg.py's gold program translated, one line per action."""
        c = self.obj(self.char)
        lines = []
        for a, objs in self.program:
            objs = [(self.i2n.get(i, n), i) for n, i in objs]
            o = [f"{n}.{i}" for n, i in objs]
            if a in ("WALK", "RUN", "FIND") and objs:
                line = f"INSIDE({c}, {o[0]})" if objs[0][1] in self.rooms else f"NEXT_TO({c}, {o[0]})"
            elif a in ("OPEN", "CLOSE", "SWITCHON", "PLUGIN", "PLUGOUT") and o:
                line = {"OPEN": "OPEN", "CLOSE": "CLOSED", "SWITCHON": "ON", "PLUGIN": "PLUGGED_IN",
                        "PLUGOUT": "PLUGGED_OUT"}[a] + f"({o[0]})"
            elif a == "PUTBACK" and len(o) == 2:
                line = f"ONTOP({o[0]}, {o[1]})"
            elif a in ("PUTIN", "POUR") and len(o) == 2:
                line = f"INSIDE({o[0]}, {o[1]})"
            elif a == "TURNTO" and o:
                line = f"FACING({c}, {o[0]})"
            elif a in ("SIT", "LIE") and o:
                line = f"ONTOP({c}, {o[0]})"
            elif a == "PUTON" and o:
                line = f"ONTOP({o[0]}, {c})"
            elif a in ("SLEEP", "WAKEUP"):
                line = a
            elif a in ACTION_PRIMS and o:
                line = f"{a}({o[0]})"
            else:
                continue
            if not lines or lines[-1] != line:
                lines.append(line)
        return lines

    def goal_lines(self):
        """gen_sg.py's goal conditions as lines, action goals first."""
        lines = []
        for a in self.entry["vh_goal"]["actions"]:
            alts = a.split("|")
            hit = next(((pa, po) for pa, po in self.program if pa in alts and po), None)
            if hit:
                lines.append(f"{hit[0]}({self.i2n.get(hit[1][0][1], hit[1][0][0])}.{hit[1][0][1]})")
            elif "SLEEP" in alts:
                lines.append("SLEEP")
        for g in self.entry["vh_goal"]["goal"]:
            if "state" in g:
                lines.append(f"{STATE_TL.get(g['state'], g['state'])}({g['class_name']}.{g['id']})")
            elif g.get("relation_type") in REL_TL and g["from_id"] in self.i2n and g["to_id"] in self.i2n:
                lines.append(f"{REL_TL[g['relation_type']]}({self.obj(g['from_id'])}, {self.obj(g['to_id'])})")
        out = []
        for line in lines:
            if line not in out:
                out.append(line)
        return out


class Gen:
    def __init__(self, rng, inst):
        self.r = rng
        self.inst = inst
        self.c = inst.obj(inst.char)

    def obj(self, relevant=0.7):
        r, inst = self.r, self.inst
        x = r.random()
        if x < 0.04:
            i = r.choice(sorted(inst.i2n))
            return r.choice([f"{inst.i2n[i]}.{i + 100000}", f"{inst.i2n[i]}", f"unicorn.{i}", "table", "fridge.x"])
        if x < relevant:
            return r.choice(inst.relevant)
        return r.choice(inst.everything)

    def literal(self):
        r = self.r
        k = r.random()
        if k < 0.3:
            return f"{r.choice(STATES)}({self.obj()})"
        if k < 0.35:
            return f"{r.choice(PROPERTIES)}({self.obj()})"
        if k < 0.6:
            rel = r.choice(["NEXT_TO", "FACING", "HOLDS_RH", "HOLDS_LH", "ONTOP", "INSIDE"])
            if rel == "INSIDE" and self.inst.room_objs and r.random() < 0.7:
                return f"INSIDE({self.c}, {r.choice(self.inst.room_objs)})"
            return f"{rel}({self.c}, {self.obj()})"
        if k < 0.8:
            return f"{r.choice(['ONTOP', 'INSIDE', 'ONTOP', 'BETWEEN', 'NEXT_TO'])}({self.obj()}, {self.obj()})"
        if k < 0.95:
            return f"{r.choice(ACTIONS)}({self.obj()})"
        return r.choice(["SLEEP", "WAKEUP", "STANDUP", "SLEEP()", f"ONTOP({self.obj()}, {self.c})"])

    def swap_arg(self, line):
        r = self.r
        m = list(LIT.finditer(line))
        if not m:
            return line
        g = r.choice(m)
        args = [a.strip() for a in g.group(2).split(",")]
        if not args or args == [""]:
            return line
        k = r.randrange(len(args))
        x = r.random()
        if x < 0.15 and len(args) == 2:
            args.reverse()
        elif x < 0.25 and "." in args[k]:
            name, i = args[k].rsplit(".", 1)
            args[k] = r.choice([name, f"{name}.{i}0", f"{name}_1.{i}", f"{r.choice(self.inst.everything).split('.')[0]}.{i}"])
        else:
            args[k] = self.obj(0.5)
        return line[: g.start(2)] + ", ".join(args) + line[g.end(2):]

    def rename(self, line):
        r = self.r
        m = LIT.search(line)
        if not m:
            return line
        name = m.group(1)
        x = r.random()
        if x < 0.4:
            pool = STATES if name in STATES else RELATIONS if name in RELATIONS else ACTIONS if name in ACTIONS else STATES
            new = r.choice(pool)
        elif x < 0.8:
            new = r.choice(ODD)
        else:
            new = r.choice([name.lower(), name.capitalize(), name + "S", name.replace("_", "")])
        return line[: m.start(1)] + new + line[m.end(1):]

    def arity(self, line):
        r = self.r
        m = LIT.search(line)
        if not m:
            return line
        args = [a.strip() for a in m.group(2).split(",") if a.strip()]
        if args and r.random() < 0.5:
            args.pop(r.randrange(len(args)))
        else:
            args.insert(r.randrange(len(args) + 1), self.obj())
        return line[: m.start(2)] + ", ".join(args) + line[m.end(2):]

    def mutate(self, lines):
        r = self.r
        p = list(lines)
        k = r.randrange(17)
        i = r.randrange(len(p)) if p else 0
        if k == 0 and p:
            del p[i]
        elif k == 1 and p:
            p.insert(i, p[i])
        elif k == 2 and len(p) > 1:
            j = min(len(p) - 1, i + 1) if r.random() < 0.6 else r.randrange(len(p))
            p[i], p[j] = p[j], p[i]
        elif k in (3, 4):
            p.insert(r.randrange(len(p) + 1), self.literal())
        elif k == 5 and p:
            p[i] = p[i][4:] if p[i].startswith("not ") else "not " + p[i]
        elif k in (6, 7) and p:
            p[i] = self.swap_arg(p[i])
        elif k == 8 and len(p) > 1 and i + 1 < len(p):
            op = r.choices([" and ", " or ", " then "], [5, 2, 3])[0]
            p[i: i + 2] = [p[i] + op + p[i + 1]]
        elif k == 9 and p:
            p[i] = r.choice([f"{p[i]} or {p[i]}", f"{p[i]} or {self.literal()}", f"not ({p[i]} and {self.literal()})",
                             f"({p[i]})", f"{p[i]} and {p[i]}"])
        elif k == 10 and p:
            p[i] = self.rename(p[i])
        elif k == 11 and p:
            p[i] = self.arity(p[i])
        elif k == 12:
            p = p[: r.randrange(len(p) + 1)]
        elif k == 13 and len(p) > 1:
            a = r.randrange(len(p))
            b = min(len(p), a + r.randint(2, 5))
            seg = p[a:b]
            r.shuffle(seg)
            p[a:b] = seg
        elif k == 14:
            o = self.obj()
            p.insert(r.randrange(len(p) + 1), r.choice([
                f"exists x. ON({o})", f"forall x. CLOSED(x)", f"ON({o}) implies OFF({o})", f"not not ON({o})",
                "SLEEP", "WAKEUP", "STANDUP", f"NEXT_TO({self.c}, {o}) then FACING({self.c}, {o})"]))
        elif k == 15 and p:
            p[i] = r.choice(["", " " + p[i] + " ", p[i].lower(), p[i].replace(", ", ","), p[i] + ".", "- " + p[i],
                             p[i].replace("(", " (", 1)])
        elif k == 16:
            o = r.choice(self.inst.relevant)
            p.insert(r.randrange(len(p) + 1), r.choice([f"OPEN({o})", f"CLOSED({o})", f"ON({o})", f"OFF({o})",
                                                        f"PLUGGED_IN({o})", f"HOLDS_LH({self.c}, {o})"]))
        return p


def syntax_variant(r, line, other):
    """One line rewritten to probe the official TL grammar (lark, Earley):
    spacing and case of connectives, parentheses, `not` forms, argument
    spelling, quantifiers, empty argument lists, keywords as names, stray
    punctuation and non-ASCII characters."""
    k = r.randrange(14)
    if k == 0:
        op = r.choice(["and", "or", "then"])
        return r.choice([f"{line}{op} {other}", f"{line} {op}{other}", f"{line}{op}{other}",
                         f"{line}   {op}\t{other}", f"{line}\n{op}\n{other}"])
    if k == 1:
        op = r.choice(["AND", "Or", "THEN", "And", "&&", "||", ",", ";", "->"])
        return f"{line} {op} {other}"
    if k == 2:
        return r.choice([f"({line})", f"(({line}))", f"({line}", f"{line})", f"( {line} ) and ({other})",
                         f"({line} or {other}) then {other}", f"{line} or ({other} and {line})",
                         f"{line} then ({other} then {line})", f"[{line}]", f"{{{line}}}"])
    if k == 3:
        return r.choice([f"not({line})", f"not{line}", f"not  {line}", f"NOT {line}", f"not not not {line}",
                         f"not ({line} then {other})", f"! {line}", f"~{line}"])
    m = LIT.search(line)
    if k <= 7 and m:
        args = [a.strip() for a in m.group(2).split(",") if a.strip()]
        if k == 4:
            inner = r.choice([",".join(args), " , ".join(args), f" {', '.join(args)} ", "\t".join(args),
                              ", ".join(args) + ",", ", ".join(args) + " ,"])
        elif k == 5:
            objs = [a.rsplit(".", 1) for a in args if "." in a]
            if not objs:
                return line + "()"
            n, i = r.choice(objs)
            a = f"{n}.{i}"
            b = r.choice([f"{n}.0{i}", f"{n}.{i}0000000000000000000000", f"-{n}.{i}", f"{n}-x.{i}", f"{n} .{i}",
                          f"{n}. {i}", f"{n}.{i}.{i}", f"{n.upper()}.{i}", f"{n}_{i}", f"{n}.{i}a", f"_{n}.{i}",
                          f"{n}\u00e9.{i}", f"2{n}.{i}", f"and.{i}", f"then.{i}", f"or", f"not.{i}"])
            inner = ", ".join(b if x == a else x for x in args)
        elif k == 6:
            inner = r.choice(["", " ", "\t"])
        else:
            inner = ", ".join(args) + f", {args[0]}" if args else "x.1"
        return line[: m.start(2)] + inner + line[m.end(2):]
    if k == 8:
        return r.choice([f"forall x. ({line})", f"exists x. ({line})", f"forn 2. x. ({line})", "forall x. (ON(x))",
                         "exists x. (CLOSED(x))", f"forall x . ( {line} )", "forall x. ON(x)", "exists x (ON(x))",
                         f"forn two. x. ({line})"])
    if k == 9:
        return r.choice([f"{line};", f"{line},", f"1. {line}", f"{line} # done", f"{line}.", f"* {line}",
                         f"'{line}'", f"{line} (optional)", f"Step 1: {line}"])
    if k == 10:
        return r.choice([line.replace(" ", "\u00a0"), line.replace("(", "\uff08", 1), line.replace(",", "\u3001"),
                         line + "\u200b", "\ufeff" + line, line.replace(".", "\u2024", 1)])
    if k == 11:
        return r.choice(["and(character.65)", "or(x.1)", "then(x.1)", "not(x.1)", "forall(x.1)", f"ON(and.1) {line}",
                         f"{line} and", f"and {line}", f"{line} or", f"then {line}", f"{line} then", "not", "()"])
    if k == 12:
        return r.choice([line.lower(), line.replace("_", ""), line.replace("(", " ( ").replace(")", " ) "),
                         line.replace("(", "  (", 1), line.replace(")", ") ", 1)])
    return r.choice(["SLEEP()", "SLEEP( )", "WAKEUP()", "STANDUP()", "SLEEP(character.65)", "SLEEP and WAKEUP",
                     "SLEEP or WAKEUP", "sleep", "Sleep", " SLEEP ", "SLEEP\n", "WAKEUP then SLEEP"])


def syntax_rows(seed, per_instance, order, insts, sources):
    """The `syntax` replies: a short source plan (at most 6 lines) with one
    or two lines rewritten by `syntax_variant`, its own random stream (so the
    other replies of a seed do not depend on how many of these are made)."""
    r = random.Random(seed * 1000003 + 17)
    for i in order:
        for _ in range(per_instance):
            tag, lines = r.choice(sources[i])
            lines = lines[: r.randint(1, 6)]
            if not lines:
                lines = ["SLEEP"]
            for _ in range(r.randint(1, 2)):
                j = r.randrange(len(lines))
                lines[j] = syntax_variant(r, lines[j], r.choice(lines))
            if not too_big(lines):
                yield {"identifier": i, "llm_output": render(r, lines), "gen": f"syntax:{tag}"}


def too_big(lines):
    prims = [m for line in lines for m in LIT.finditer(line)] 
    branching = sum(1 for m in prims if m.group(1) in ("CLEAN", "INSIDE") or
                    (m.group(1) == "ONTOP" and m.group(2).startswith("character.")))
    return len(prims) > 24 or branching > 6


def render(r, lines):
    body = {"necessity_to_use_action": r.choice(["no", "yes"]), "actions_to_include": [], "output": lines}
    if r.random() < 0.75:
        return json.dumps(body, indent=r.choice([None, None, 2]))
    text = json.dumps(body)
    slip = r.randrange(12)
    if slip == 0:
        return "Here is the plan:\n" + text + "\nHope it helps."
    if slip == 1:
        return "```json\n" + json.dumps(body, indent=2) + "\n```"
    if slip == 2:
        return text[: r.randrange(len(text) + 1)]
    if slip == 3:
        return json.dumps({"output": " then ".join(lines)})
    if slip == 4:
        return json.dumps({"output": lines + [r.choice([1, None, ["ON(x.1)"], {"a": 1}])]})
    if slip == 5:
        return json.dumps({"plan": lines})
    if slip == 6:
        return json.dumps({"Output": lines})
    if slip == 7:
        return ""
    if slip == 8:
        return json.dumps({"output": lines, "note": "{see above}"})
    if slip == 9:
        return "\n".join(lines)
    if slip == 10:
        return text.replace('"', "'")
    return "{" + json.dumps({"output": lines}) + "}"


def plan_of(text):
    m = re.search(r"{[^{}]*}", (text or "").strip().replace("}}", "}"))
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
    ap.add_argument("--per-instance", type=int, default=15)
    ap.add_argument("--syntax-per-instance", type=int, default=0)
    ap.add_argument("--peer")
    ap.add_argument("--parity", default=PARITY)
    a = ap.parse_args()
    import virtualhome_eval

    pkg = os.path.dirname(virtualhome_eval.__file__)
    tasks = json.load(open(os.path.join(pkg, "resources", "task_state_LTL_formula_accurate.json")))["scene_1"]
    entries = {f"scene_1_{fid}": e for t in tasks.values() for fid, e in t.items()}
    variants = sorted(os.listdir(a.parity))
    files = [("parity", os.path.join(a.parity, v, "input/virtualhome/subgoal_decomposition", f"{v}_outputs.json"))
             for v in variants]
    ids = [e["identifier"] for e in json.load(open(files[variants.index("gt_program")][1]))]
    if a.peer:
        files.append(("peer", a.peer))
    insts = {i: Instance(pkg, i[len("scene_1_"):], entries[i]) for i in ids}
    sources = {i: [("program", insts[i].program_lines()), ("goals", insts[i].goal_lines())] for i in ids}
    for tag, path in files:
        for e in json.load(open(path)):
            p = plan_of(e.get("llm_output"))
            if p and e["identifier"] in sources and (tag, p) not in sources[e["identifier"]]:
                sources[e["identifier"]].append((tag, p))
    rng = random.Random(a.seed)
    order = list(ids)
    rng.shuffle(order)
    with open(a.out, "w") as out:
        for i in order:
            g = Gen(rng, insts[i])
            for _ in range(a.per_instance):
                while True:
                    x = rng.random()
                    if x < 0.08:
                        lines, gen = [g.literal() for _ in range(rng.randint(1, 10))], "random"
                    else:
                        tag, lines = sources[i][rng.randrange(2)] if x < 0.5 else rng.choice(sources[i])
                        lines = copy.copy(lines)
                        for _ in range(rng.randint(0 if x < 0.2 else 1, 4)):
                            lines = g.mutate(lines)
                        gen = f"mutant:{tag}"
                    if not too_big(lines):
                        break
                out.write(json.dumps({"identifier": i, "llm_output": render(rng, lines), "gen": gen}) + "\n")
        for row in syntax_rows(a.seed, a.syntax_per_instance, order, insts, sources):
            out.write(json.dumps(row) + "\n")


if __name__ == "__main__":
    main()
