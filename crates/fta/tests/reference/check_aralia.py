"""Independent check of Aralia values with CUDD (Python package `dd`, dd.cudd), outside the
Rust engine: exact P(top) by Shannon decomposition on CUDD's BDD, and the number of minimal
cut sets of a coherent tree as the model count of

    g(x) = f(x) AND  AND_i ( NOT x_i OR NOT f(x)|x_i=0 )

(x is a minimal true point of a monotone f iff f(x) and no single failed event can be
repaired with f still true): a characterisation independent of Rauzy's recursion.

Run from the repository root in a venv outside it (pip install dd==0.6.0):
    /work/venv-ref/bin/python crates/fta/tests/reference/check_aralia.py das9204 edf9206 jbd9601 \
        > crates/fta/tests/reference/aralia_cudd.json
Reads ../shared/data/fta/aralia/NAME.xml (CC BY-SA 4.0, not in this repository).
"""
import json
import sys
import xml.etree.ElementTree as ET

from dd import cudd

DATA = "../shared/data/fta/aralia"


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


def build(name):
    gates, probs = load(name)
    used = {a.get("name") for b in gates.values() for a in b if a.tag == "gate"}
    (top,) = [g for g in gates if g not in used]
    bdd = cudd.BDD()
    bdd.configure(reordering=True)
    for e in probs:
        bdd.declare(e)
    memo = {}

    def gate(g):
        if g in memo:
            return memo[g]
        body = gates[g]
        args = [gate(a.get("name")) if a.tag == "gate" else bdd.var(a.get("name")) for a in body]
        op = body.tag
        if op == "and":
            r = bdd.true
            for a in args:
                r &= a
        elif op == "or":
            r = bdd.false
            for a in args:
                r |= a
        elif op == "not":
            r = ~args[0]
        elif op == "xor":
            r = bdd.false
            for a in args:
                r ^= a
        elif op == "atleast":
            k = int(body.get("min"))
            t = [bdd.true] + [bdd.false] * k
            for a in args:
                for j in range(k, 0, -1):
                    t[j] = (a & t[j - 1]) | t[j]
            r = t[k]
        else:
            raise ValueError(op)
        memo[g] = r
        return r

    return bdd, gate(top), probs, top


def probability(bdd, f, probs):
    memo = {}
    sys.setrecursionlimit(100000)

    def p(u):
        if u == bdd.true:
            return 1.0
        if u == bdd.false:
            return 0.0
        k = int(u)
        if k not in memo:
            pv = probs[u.var]
            memo[k] = pv * p(u.high) + (1 - pv) * p(u.low)
        return memo[k]

    return p(f)


def mcs_count(bdd, f, names):
    g = f
    for e in names:
        g &= ~bdd.var(e) | ~bdd.let({e: False}, f)
    return bdd.count(g, nvars=len(names))


def main():
    out = {"tool": "CUDD via dd 0.6.0 (dd.cudd), script crates/fta/tests/reference/check_aralia.py", "trees": {}}
    for name in sys.argv[1:]:
        bdd, f, probs, top = build(name)
        names = sorted(bdd.support(f))
        out["trees"][name] = {
            "top": top,
            "p": probability(bdd, f, probs),
            "mcs": mcs_count(bdd, f, names),
        }
        print(name, out["trees"][name], file=sys.stderr)
    json.dump(out, sys.stdout, indent=1)
    print()


main()
