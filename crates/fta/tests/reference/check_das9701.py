"""Independent check of das9701 (Aralia, 992 negated events) with CUDD (Python `dd` 0.6.0,
dd.cudd), outside the Rust engine:

- the exact P(top) by Shannon decomposition on CUDD's BDD (complement edges, CUDD's own
  garbage collection), built under SCRAM's topological variable order (post-order, a gate's
  sub-gates then its events, each sorted by decreasing number of parents) without reordering;
- the number of minimal cut sets of the non-coherent tree, i.e. of the minimal elements of its
  true points (what Rauzy's minsol and SCRAM's default products give): those are the minimal
  true points of the monotone closure f+(x) = OR_{y <= x} f(y), built one variable at a time
  (f+ = f|x=0 OR (x AND f|x=1)), and counted as the models of
  f+(x) AND  AND_i ( NOT x_i OR NOT f+(x)|x_i=0 ).

Run from the repository root in a venv outside it (pip install dd==0.6.0):
    /work/venv-ref/bin/python crates/fta/tests/reference/check_das9701.py \\
        > crates/fta/tests/reference/das9701_cudd.json
Reads ../shared/data/fta/aralia/das9701.xml (CC BY-SA 4.0, not in this repository).
"""
import json
import sys
import time
import xml.etree.ElementTree as ET

from dd import cudd

DATA = "../shared/data/fta/aralia"
sys.setrecursionlimit(1000000)


def load(name):
    root = ET.parse(f"{DATA}/{name}.xml").getroot()
    gates, probs = {}, {}
    for el in root.iter():
        if el.tag == "define-gate":
            (body,) = list(el)
            gates[el.get("name")] = body
        elif el.tag == "define-basic-event":
            probs[el.get("name")] = float(el.find("float").get("value"))
    return gates, probs


def leaves(body):
    for a in body:
        if a.tag == "not":
            (a,) = list(a)
        yield a.tag, a.get("name")


def topological_order(gates, top):
    parents = {}
    for body in gates.values():
        for n in {n for _, n in leaves(body)}:
            parents[n] = parents.get(n, 0) + 1
    order, seen = [], set()

    def visit(g):
        seen.add(g)
        args = list(dict.fromkeys(leaves(gates[g])))
        for _, n in sorted((a for a in args if a[0] == "gate"), key=lambda a: -parents[a[1]]):
            if n not in seen:
                visit(n)
        for _, n in sorted((a for a in args if a[0] != "gate"), key=lambda a: -parents[a[1]]):
            if n not in seen:
                seen.add(n)
                order.append(n)

    visit(top)
    return order


def build(gates, top, bdd):
    refs = {}
    for body in gates.values():
        for k, n in leaves(body):
            if k == "gate":
                refs[n] = refs.get(n, 0) + 1
    memo = {}

    def lit(a):
        if a.tag == "not":
            (x,) = list(a)
            return ~lit(x)
        if a.tag == "basic-event":
            return bdd.var(a.get("name"))
        n = a.get("name")
        r = gate(n)
        refs[n] -= 1
        if refs[n] == 0:
            del memo[n]  # let CUDD collect it
        return r

    def gate(g):
        if g in memo:
            return memo[g]
        body = gates[g]
        r = bdd.true if body.tag == "and" else bdd.false
        for a in body:
            r = (r & lit(a)) if body.tag == "and" else (r | lit(a))
        memo[g] = r
        return r

    return gate(top)


def probability(bdd, f, probs):
    memo = {}

    def p(u):
        if u == bdd.true:
            return 1.0
        if u == bdd.false:
            return 0.0
        k = int(u)  # distinguishes complemented edges
        if k not in memo:
            pv = probs[u.var]
            memo[k] = pv * p(u.high) + (1 - pv) * p(u.low)
        return memo[k]

    return p(f)


def minimal_count(bdd, f, names):
    up = f
    for x in names:
        up = bdd.let({x: False}, up) | (bdd.var(x) & bdd.let({x: True}, up))
    g = up
    for x in names:
        g &= ~bdd.var(x) | ~bdd.let({x: False}, up)
    return bdd.count(g, nvars=len(names))


def main():
    t0 = time.time()
    gates, probs = load("das9701")
    used = {n for body in gates.values() for k, n in leaves(body) if k == "gate"}
    (top,) = [g for g in gates if g not in used]
    order = topological_order(gates, top)
    bdd = cudd.BDD()
    bdd.configure(reordering=False)
    for e in order:
        bdd.declare(e)
    f = build(gates, top, bdd)
    out = {
        "tool": "CUDD via dd 0.6.0 (dd.cudd), crates/fta/tests/reference/check_das9701.py",
        "tree": "das9701",
        "top": top,
        "order": "SCRAM topological, no reordering",
        "bdd_nodes_complement_edges": len(f),
        "p": probability(bdd, f, probs),
    }
    print(out, time.time() - t0, file=sys.stderr, flush=True)
    if "--no-mcs" not in sys.argv:
        out["mcs"] = minimal_count(bdd, f, sorted(bdd.support(f)))
    out["seconds"] = round(time.time() - t0)
    json.dump(out, sys.stdout, indent=1)
    print()


main()
