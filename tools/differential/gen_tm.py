"""Generate transition-modeling replies for differential testing (VirtualHome
or BEHAVIOR), deterministically from a seed.

Each instance of the official `success_task.json` gets replies made from its
gold action definitions (`gold_action.json`, the actions `id2action.json`
lists for it) and, with `--peer FILE`, from a real reply of that instance:
actions dropped, duplicated, reordered, renamed (to another action of the
domain or to an unknown one) and added; precondition and effect conjuncts
dropped, duplicated, negated, double-negated, wrapped in `or` / `and`,
renamed to another predicate of the same arity, to a predicate of the other
environment or to an unknown one; arguments swapped, renamed and dropped;
bodies emptied (`()`), replaced by one literal, nested deeply; `forall` /
`when` clauses removed and added; parameters changed; comments and case
changes; and format slips (fences, prose, single quotes, a missing `output`
key, raw PDDL without JSON, unbalanced or missing parentheses, truncation,
`:precondition` or `:effect` missing, an empty reply).

Every reply is flagged `"planner": true` or false: the harness runs Fast
Downward on the first `--planner-per-instance` replies of each instance (the
gold reply and the first mutants) and only the logic-form comparison on the
rest, so the corpus can hold many replies while its planner verdicts stay
affordable.

Writes JSONL {"identifier", "llm_output", "gen", "planner"}.
"""
import argparse
import json
import os
import random
import re


def tokens(text):
    return re.findall(r"\(|\)|[^\s()]+", text)


def parse(text):
    """An S-expression as nested lists of atoms; None when unbalanced."""
    stack = [[]]
    for t in tokens(text):
        if t == "(":
            stack.append([])
        elif t == ")":
            if len(stack) == 1:
                return None
            done = stack.pop()
            stack[-1].append(done)
        else:
            stack[-1].append(t)
    if len(stack) != 1 or len(stack[0]) != 1:
        return None
    return stack[0][0]


def show(s):
    if isinstance(s, list):
        return "(" + " ".join(show(x) for x in s) + ")"
    return s


def literals(s, out):
    """Every atomic literal (a list whose head is a predicate name) of `s`."""
    if isinstance(s, list) and s:
        head = s[0]
        if head in ("and", "or", "not", "when", "forall", "exists", "imply"):
            for x in s[1:]:
                literals(x, out)
        elif isinstance(head, str) and not head.startswith("?"):
            out.append(s)
    return out


class Gen:
    def __init__(self, rng, env, gold, predicates, other_predicates, actions):
        self.r = rng
        self.env = env
        self.gold = gold
        self.predicates = predicates
        self.other = other_predicates
        self.actions = actions

    def arity_table(self):
        table = {}
        for a in self.gold.values():
            for part in ("action_preconditions", "action_effects"):
                s = parse(a[part])
                for lit in literals(s, []) if s is not None else []:
                    table.setdefault(lit[0], len(lit) - 1)
        return table

    def variables(self, action):
        return re.findall(r"\?[\w-]+", action["action_parameters"]) or ["?x"]

    def new_literal(self, action):
        r = self.r
        table = self.arity_table()
        name = r.choice(self.predicates)
        n = table.get(name, r.choice([1, 2]))
        vs = self.variables(action)
        return [name] + [r.choice(vs) for _ in range(n)]

    def mutate_body(self, body, action):
        """One change to a precondition or effect (an S-expression)."""
        r = self.r
        s = parse(body)
        if s is None:
            return body
        lits = literals(s, [])
        k = r.randrange(15)
        if k == 0:
            return "()"
        if k == 1:
            return show(self.new_literal(action))
        if k == 2:
            return show(["and"] + [self.new_literal(action) for _ in range(r.randint(1, 4))])
        if k == 3 and lits:
            lit = r.choice(lits)
            lit[:] = ["not", list(lit)]
            return show(s)
        if k == 4 and lits:
            lit = r.choice(lits)
            lit[:] = ["not", ["not", list(lit)]]
            return show(s)
        if k == 5 and lits:
            lit = r.choice(lits)
            lit[0] = r.choice(self.predicates)
            return show(s)
        if k == 6 and lits:
            lit = r.choice(lits)
            lit[0] = r.choice(self.other + ["unknown_pred", lit[0].upper()])
            return show(s)
        if k == 7 and lits:
            lit = r.choice(lits)
            if len(lit) > 2:
                i, j = r.sample(range(1, len(lit)), 2)
                lit[i], lit[j] = lit[j], lit[i]
            elif len(lit) == 2:
                lit[1] = r.choice(self.variables(action) + ["?nobody"])
            return show(s)
        if k == 8 and lits:
            lit = r.choice(lits)
            if len(lit) > 1:
                del lit[-1]
            return show(s)
        if k == 9 and isinstance(s, list) and s and s[0] == "and" and len(s) > 2:
            del s[r.randrange(1, len(s))]
            return show(s)
        if k == 10 and isinstance(s, list) and s and s[0] == "and" and len(s) > 1:
            s.insert(r.randrange(1, len(s) + 1), list(s[r.randrange(1, len(s))]))
            return show(s)
        if k == 11 and lits:
            a, b = r.choice(lits), self.new_literal(action)
            a[:] = ["or", list(a), b]
            return show(s)
        if k == 12:
            depth = r.randint(2, 30)
            out = show(s)
            for _ in range(depth):
                out = "(and " + out + ")"
            return out
        if k == 13:
            vs = self.variables(action)
            return show(["and", s, ["forall", ["?o", "-", "object"], ["when", self.new_literal(action), ["not", [r.choice(self.predicates), r.choice(vs), "?o"]]]]])
        if isinstance(s, list) and s and s[0] == "and" and len(s) > 1:
            s.append(self.new_literal(action))
            return show(s)
        return show(["and", s, self.new_literal(action)])

    def mutate_actions(self, acts):
        """`acts`: list of dicts with name/parameters/preconditions/effects."""
        r = self.r
        acts = [dict(a) for a in acts]
        for _ in range(r.choice([1, 1, 1, 2, 3])):
            k = r.randrange(12)
            if not acts:
                break
            i = r.randrange(len(acts))
            a = acts[i]
            if k == 0 and len(acts) > 1:
                del acts[i]
            elif k == 1:
                acts.insert(r.randrange(len(acts) + 1), dict(a))
            elif k == 2:
                r.shuffle(acts)
            elif k == 3:
                a["action_name"] = r.choice(self.actions + ["fly_away", a["action_name"] + "_2", a["action_name"].upper()])
            elif k == 4:
                other = r.choice(self.actions)
                acts.append({
                    "action_name": other,
                    "action_parameters": a["action_parameters"],
                    "action_preconditions": a["action_preconditions"],
                    "action_effects": a["action_effects"],
                })
            elif k == 5:
                a["action_parameters"] = r.choice(["()", "(?x - object)", a["action_parameters"].replace("?", "?v_")])
            elif k in (6, 7, 8):
                a["action_preconditions"] = self.mutate_body(a["action_preconditions"], a)
            else:
                a["action_effects"] = self.mutate_body(a["action_effects"], a)
        return acts


def pddl(acts, style):
    parts = []
    for a in acts:
        if style == 0:
            parts.append(
                f"(:action {a['action_name']}\n  :parameters {a['action_parameters']}\n"
                f"  :precondition {a['action_preconditions']}\n  :effect {a['action_effects']}\n)"
            )
        else:
            parts.append(
                f"(:action {a['action_name']} :parameters {a['action_parameters']} "
                f":precondition {a['action_preconditions']} :effect {a['action_effects']})"
            )
    return "\n".join(parts)


def slip(rng, text):
    """A format slip of a whole reply."""
    body = json.dumps({"output": text})
    k = rng.randrange(16)
    if k == 0:
        return "```json\n" + body + "\n```"
    if k == 1:
        return "Here are the actions:\n" + body
    if k == 2:
        return text
    if k == 3:
        return body.replace('"', "'")
    if k == 4:
        return json.dumps({"actions": text})
    if k == 5:
        return body[: rng.randrange(1, max(2, len(body)))]
    if k == 6:
        return text.replace(":precondition", ":pre", 1)
    if k == 7:
        return json.dumps({"output": text.replace(":effect", ":effects", 1)})
    if k == 8:
        return json.dumps({"output": text[: rng.randrange(1, max(2, len(text)))]})
    if k == 9:
        return ""
    if k == 10:
        return json.dumps({"output": "; comment line\n" + text.replace("\n", " ; note\n", 1)})
    if k == 11:
        return json.dumps({"output": text + ")"})
    if k == 12:
        return json.dumps({"output": text.replace(")", "", 1)})
    if k == 13:
        return json.dumps({"output": text.upper()})
    if k == 14:
        return json.dumps({"output": []})
    return json.dumps({"output": "(:action " + text.split("(:action", 2)[-1]})


def peer_actions(reply):
    try:
        text = json.loads(reply)["output"]
    except Exception:
        return None
    acts = []
    for m in re.finditer(r"\(:action\s+(\w+)", text):
        start = m.end()
        seg = text[start:]
        nxt = seg.find("(:action")
        seg = seg if nxt == -1 else seg[:nxt]
        def block(key):
            i = seg.find(key)
            if i == -1:
                return None
            j = seg.find("(", i)
            depth = 0
            for k in range(j, len(seg)):
                depth += seg[k] == "("
                depth -= seg[k] == ")"
                if depth == 0:
                    return " ".join(seg[j:k + 1].split())
            return None
        p, pre, eff = block(":parameters"), block(":precondition"), block(":effect")
        if None in (p, pre, eff):
            return None
        acts.append({"action_name": m.group(1), "action_parameters": p,
                     "action_preconditions": pre, "action_effects": eff})
    return acts or None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--env", choices=["virtualhome", "behavior"], required=True)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--per-instance", type=int, default=10)
    ap.add_argument("--planner-per-instance", type=int, default=2)
    ap.add_argument("--peer")
    a = ap.parse_args()
    import virtualhome_eval
    res = os.path.join(os.path.dirname(virtualhome_eval.__file__), "resources")
    load = lambda env, f: json.load(open(os.path.join(res, env, f)))
    gold = load(a.env, "gold_action.json")
    id2action = load(a.env, "id2action.json")
    ids = load(a.env, "success_task.json")
    predicates = sorted(load(a.env, "predicates_category.json"))
    other_env = "behavior" if a.env == "virtualhome" else "virtualhome"
    other = sorted(set(load(other_env, "predicates_category.json")) - set(predicates))
    actions = sorted(gold)
    peer = {}
    if a.peer:
        for e in json.load(open(a.peer)):
            ident = e["identifier"]
            if a.env == "virtualhome":
                if not ident.startswith("scene_1_"):
                    continue
                ident = ident[len("scene_1_"):]
            peer[ident] = e["llm_output"]
    rng = random.Random(a.seed)
    n = 0
    with open(a.out, "w") as out:
        for fid in ids:
            names = id2action.get(fid, [])
            mine = {k: gold[k] for k in names if k in gold}
            g = Gen(rng, a.env, mine or gold, predicates, other, actions)
            gold_acts = [dict(gold[k]) for k in names if k in gold]
            real = peer_actions(peer[fid]) if fid in peer else None
            replies = [(json.dumps({"output": pddl(gold_acts, 0)}), "gold")]
            if fid in peer:
                replies.append((peer[fid], "peer"))
            while len(replies) < a.per_instance:
                base = real if real and rng.random() < 0.4 else gold_acts
                kind = "peer_mutant" if base is real else "gold_mutant"
                acts = g.mutate_actions(base)
                text = pddl(acts, rng.randrange(2))
                if rng.random() < 0.15:
                    replies.append((slip(rng, text), kind + "_slip"))
                else:
                    replies.append((json.dumps({"output": text}), kind))
            for i, (reply, kind) in enumerate(replies[: a.per_instance]):
                out.write(json.dumps({"identifier": fid, "llm_output": reply, "gen": kind,
                                      "planner": i < a.planner_per_instance}) + "\n")
                n += 1
    print(f"{a.out}: {n} replies")


if __name__ == "__main__":
    main()
