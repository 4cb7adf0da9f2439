#!/usr/bin/env python3
"""Write a growth series of sparse active-recognition POMDPs in Cassandra's .pomdp format.

The models have the shape of the paper's POMDP-RC (Wang et al.): a hidden class X, a view Z on a view
circle and a remaining budget B, plus an absorbing `term` state.

- states: every (class, view, budget) triple, then `term` (the last index);
- actions: `cw` and `ccw` move to the next view on the circle (success 0.9, else the platform stays),
  `look0 .. look{L-1}` read one of L sensors at the current view, and `c0 .. c{K-1}` declare a class and end the
  episode (r_c = +10 when right, r_p = -5 when wrong). Moving and looking spend one budget unit; with
  no budget left they end the episode with r_p;
- observations: after a move, the view reached (`v*`), so the view stays known; after a look, one
  of F feature symbols (`f*`): the symbol of the (class, view, sensor) with probability 0.6, the
  others uniformly; after a declaration, `done`.

Every state has at most two successors, so T holds about 1.1 |S| |A| nonzeros and the files grow
linearly with |S|. Usage:

    python3 benches/sarsop_growth.py OUT_DIR [--sizes 1k,2k,5k,10k,25k]

(`--sizes tiny` writes the 37-state test fixture crates/pomdp-core/tests/fixtures/recog-37.pomdp.)

writes OUT_DIR/recog-<states>.pomdp for each size and prints one line per file (name, |S|, |A|, |O|,
bytes). Deterministic: the same arguments give the same bytes.
"""

import argparse
import os
import sys

# (classes, views, budget levels, sensors) per size label; |S| = classes * views * levels + 1.
SIZES = {
    "tiny": (3, 4, 3, 2),
    "1k": (10, 20, 5, 2),
    "2k": (11, 20, 10, 2),
    "5k": (20, 25, 10, 3),
    "10k": (20, 25, 20, 3),
    "25k": (25, 40, 25, 4),
}
FEATURES = 16
R_CORRECT = 10
R_WRONG = -5
P_MOVE = 0.9
P_SIGNAL = 0.6


def write_model(path, classes, views, levels, sensors):
    n = classes * views * levels
    term = n

    def idx(c, v, b):
        return (c * views + v) * levels + b

    looks = [f"look{j}" for j in range(sensors)]
    actions = ["cw", "ccw"] + looks + [f"c{k}" for k in range(classes)]
    observations = [f"v{v}" for v in range(views)] + [f"f{f}" for f in range(FEATURES)] + ["done"]
    out = []
    w = out.append
    w(f"# active recognition: {classes} classes x {views} views x {levels} budget levels + term, {sensors} sensors\n")
    w("discount: 0.95\nvalues: reward\n")
    w(f"states: {n + 1}\n")
    w("actions: " + " ".join(actions) + "\n")
    w("observations: " + " ".join(observations) + "\n")
    # Start: every class equally likely, at view 0 with the whole budget.
    start = ["0"] * (n + 1)
    for c in range(classes):
        start[idx(c, 0, levels - 1)] = repr(1.0 / classes)
    w("start: " + " ".join(start) + "\n")
    # Declarations end the episode (a wildcard over start states, `term` included).
    for k in range(classes):
        w(f"T: c{k} : * : {term} 1\n")
    # Moves and looks.
    for c in range(classes):
        for v in range(views):
            for b in range(levels):
                s = idx(c, v, b)
                if b == 0:
                    for name in ["cw", "ccw"] + looks:
                        w(f"T: {name} : {s} : {term} 1\n")
                    continue
                for name, step in (("cw", 1), ("ccw", -1)):
                    s2 = idx(c, (v + step) % views, b - 1)
                    stay = idx(c, v, b - 1)
                    w(f"T: {name} : {s} : {s2} {P_MOVE}\nT: {name} : {s} : {stay} {1 - P_MOVE:.1f}\n")
                for name in looks:
                    w(f"T: {name} : {s} : {idx(c, v, b - 1)} 1\n")
    w(f"T: * : {term} : {term} 1\n")
    # Observations: the view after a move, a feature after a look, `done` after a declaration.
    for k in range(classes):
        w(f"O: c{k} : * : done 1\n")
    noise = (1 - P_SIGNAL) / (FEATURES - 1)
    for c in range(classes):
        for v in range(views):
            rows = []
            for j in range(sensors):
                signal = (c * 7 + v * 3 + j * 5) % FEATURES
                row = ["0"] * len(observations)
                for f in range(FEATURES):
                    row[views + f] = repr(P_SIGNAL if f == signal else noise)
                rows.append(" ".join(row))
            for b in range(levels):
                s = idx(c, v, b)
                w(f"O: cw : {s} : v{v} 1\nO: ccw : {s} : v{v} 1\n")
                for j in range(sensors):
                    w(f"O: look{j} : {s}\n{rows[j]}\n")
    w(f"O: * : {term} : done 1\n")
    # Rewards: wrong declarations, then the right ones; moving or looking without budget fails.
    for k in range(classes):
        w(f"R: c{k} : * : * : * {R_WRONG}\n")
    for c in range(classes):
        for v in range(views):
            for b in range(levels):
                w(f"R: c{c} : {idx(c, v, b)} : * : * {R_CORRECT}\n")
                if b == 0:
                    for name in ["cw", "ccw"] + looks:
                        w(f"R: {name} : {idx(c, v, b)} : * : * {R_WRONG}\n")
    w(f"R: * : {term} : * : * 0\n")
    text = "".join(out)
    with open(path, "w") as f:
        f.write(text)
    return n + 1, len(actions), len(observations), len(text)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out_dir")
    default = ",".join(k for k in SIZES if k != "tiny")
    ap.add_argument("--sizes", default=default, help="comma-separated labels of " + ", ".join(SIZES))
    args = ap.parse_args()
    os.makedirs(args.out_dir, exist_ok=True)
    for label in args.sizes.split(","):
        if label not in SIZES:
            sys.exit(f"unknown size {label!r}; choose among {', '.join(SIZES)}")
        classes, views, levels, sensors = SIZES[label]
        states = classes * views * levels + 1
        path = os.path.join(args.out_dir, f"recog-{states}.pomdp")
        ns, na, no, size = write_model(path, classes, views, levels, sensors)
        print(f"{path} states={ns} actions={na} observations={no} bytes={size}")


if __name__ == "__main__":
    main()
