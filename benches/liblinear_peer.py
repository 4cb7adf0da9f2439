#!/usr/bin/env python3
"""Side-by-side training benchmark: LIBLINEAR vs. the `discriminative` crate on UCI mfeat.

Setup (once):
    pip install liblinear-official          # LIBLINEAR 2.50's Python binding (builds the C++ library)
    CARGO_TARGET_DIR=/work/targets/discriminative \
        cargo build --release -p activerec-benches --bin train_linear

Run (from the repository root):
    python3 benches/liblinear_peer.py [--reps 7] [--bin PATH/train_linear] [--out DIR]

What it does, so that the only difference between the two sides is the trainer:
  1. reads the six mfeat feature sets from benches/data/mfeat/*.csv.gz (and their
     concatenation, 649 features);
  2. makes one seeded stratified split, 100 train / 100 test rows per digit;
  3. min-max scales every feature to [0, 1] with the train minimum and maximum (constant
     features become 0), the scaling LIBLINEAR's guide recommends;
  4. writes scaled train/test CSV files (features then 0-based label, shortest round-trip
     decimal repr) to --out, and reads them back, so both sides train on identical doubles;
  5. for each solver (LIBLINEAR -s 1, 2, 3, 7, 4) with C = 1, eps = 0.1 (0.01 for the primal
     -s 2, LIBLINEAR's default for it; --eps and --eps-primal), bias 1 and the default
     iteration caps (with the primal Newton fallback of -s 1 / -s 7 on both sides): times
     LIBLINEAR's C `train()` call alone (problem already converted to its sparse nodes) and
     our `LinearModel::fit` alone (inside the Rust binary, with rayon's default pool and with
     one thread), one warm-up then --reps timed runs each, and reports the median times, the
     ratios (ours / LIBLINEAR) and the test accuracies averaged over the runs (the runs use
     different coordinate orders on both sides; with eps = 0.1 the accuracy of a single run
     moves by up to a few points on the weak feature sets);
  6. prints a markdown table.
"""
import argparse
import gzip
import json
import os
import statistics
import subprocess
import sys
import time
from ctypes import pointer

import numpy as np
import scipy.sparse as sp
from liblinear import liblinear as ll
from liblinear import liblinearutil as llu

HERE = os.path.dirname(os.path.abspath(__file__))
SETS = ["fou", "fac", "kar", "pix", "zer", "mor"]
SOLVERS = [(1, "L2-loss SVM dual"), (2, "L2-loss SVM primal"), (3, "L1-loss SVM dual"), (7, "logistic dual"),
           (4, "Crammer-Singer")]


def load(name):
    with gzip.open(os.path.join(HERE, "data", "mfeat", f"mfeat-{name}.csv.gz"), "rt") as f:
        a = np.loadtxt(f, delimiter=",", skiprows=1)
    return a[:, :-1], a[:, -1].astype(int)


def split(y, per_class, seed):
    rng = np.random.RandomState(seed)
    train, test = [], []
    for c in np.unique(y):
        idx = np.flatnonzero(y == c)
        idx = idx[rng.permutation(len(idx))]
        train += list(idx[:per_class])
        test += list(idx[per_class:])
    return np.array(sorted(train)), np.array(sorted(test))


def scale(xtr, xte):
    lo, hi = xtr.min(axis=0), xtr.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    return (xtr - lo) / span, (xte - lo) / span


def write_csv(path, x, y):
    with open(path, "w") as f:
        for row, label in zip(x, y):
            f.write(",".join(repr(float(v)) for v in row) + f",{int(label)}\n")


def read_csv(path):
    a = np.loadtxt(path, delimiter=",", ndmin=2)
    return a[:, :-1], a[:, -1].astype(int)


def time_liblinear(xtr, ytr, xte, yte, solver, c, eps, bias, reps):
    """Median time of the C train() call alone, mean test accuracy over the runs (each run
    continues LIBLINEAR's rand() sequence, so each uses other coordinate orders), and whether
    a verbose run reported reaching the iteration cap (for -s 1/-s 7 it then switches to its
    primal Newton solver, -s 2/-s 0)."""
    prob = ll.problem(ytr.astype(float), sp.csr_matrix(xtr))
    prob.set_bias(bias)
    log = []
    catch = ll.PRINT_STRING_FUN(lambda s: log.append(s.decode()))
    param = ll.parameter(f"-s {solver} -c {c} -e {eps} -B {bias}")
    ll.liblinear.set_print_string_function(catch)
    ll.liblinear.free_and_destroy_model(pointer(ll.liblinear.train(prob, param)))
    capped = any("reaching max number of iterations" in s for s in log)
    quiet = ll.parameter(f"-s {solver} -c {c} -e {eps} -B {bias} -q")
    ll.liblinear.set_print_string_function(quiet.print_func)
    times, accs = [], []
    xte_csr = sp.csr_matrix(xte)
    for r in range(reps + 1):
        t0 = time.perf_counter()
        m = ll.liblinear.train(prob, quiet)
        dt = time.perf_counter() - t0
        model = ll.toPyModel(m)
        if r > 0:
            times.append(dt)
            _, (acc, _, _), _ = llu.predict(yte.astype(float), xte_csr, model, "-q")
            accs.append(acc / 100.0)
    return statistics.median(times), statistics.mean(accs), capped


def time_ours(binary, train_path, test_path, solver, c, eps, bias, reps, seed, threads=None):
    env = dict(os.environ)
    if threads is not None:
        env["RAYON_NUM_THREADS"] = str(threads)
    out = subprocess.run(
        [binary, train_path, test_path, str(solver), str(c), str(eps), str(bias), str(reps), str(seed)],
        check=True, capture_output=True, text=True, env=env,
    ).stdout
    r = json.loads(out)
    return r["median_s"], r["accuracy"], r["hit_max_iter"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--reps", type=int, default=7)
    ap.add_argument("--seed", type=int, default=2024)
    ap.add_argument("--c", type=float, default=1.0)
    ap.add_argument("--eps", type=float, default=0.1)
    ap.add_argument("--eps-primal", type=float, default=0.01)
    ap.add_argument("--bias", type=float, default=1.0)
    ap.add_argument("--out", default="/tmp/activerec-mfeat-scaled")
    ap.add_argument("--bin", default=os.path.join(
        os.environ.get("CARGO_TARGET_DIR", os.path.join(HERE, "..", "target")), "release", "train_linear"))
    ap.add_argument("--solvers", default="1,2,3,7,4")
    ap.add_argument("--sets", default=",".join(SETS + ["all"]))
    args = ap.parse_args()
    if not os.path.exists(args.bin):
        sys.exit(f"{args.bin} not found: build it first (see the docstring)")
    os.makedirs(args.out, exist_ok=True)
    data = {s: load(s) for s in SETS}
    y = data["fou"][1]
    assert all((d[1] == y).all() for d in data.values()), "row i must be the same digit in every file"
    data["all"] = (np.hstack([data[s][0] for s in SETS]), y)
    tr, te = split(y, 100, args.seed)
    solvers = [s for s in SOLVERS if str(s[0]) in args.solvers.split(",")]
    print(f"LIBLINEAR 2.50 (liblinear-official), C={args.c}, eps={args.eps} (-s 2: {args.eps_primal}), bias={args.bias},"
          f" median time and mean accuracy of {args.reps} runs, split seed {args.seed}, 100/100 per class."
          f" `ours` uses rayon's default pool (one-vs-rest classes in parallel), `ours 1T` RAYON_NUM_THREADS=1;"
          f" ratio = ours / LIBLINEAR. `cap`: some dual problem reached the iteration cap (on both sides -s 1"
          f" then switches to the primal Newton method -s 2, -s 7 to -s 0, and the time includes it).\n")
    print("| features | dim | solver | LIBLINEAR (ms) | ours (ms) | ratio | ours 1T (ms) | ratio 1T | LIBLINEAR acc % | our acc % |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name in args.sets.split(","):
        x, yy = data[name]
        xtr, xte = scale(x[tr], x[te])
        ptr, pte = os.path.join(args.out, f"{name}-train.csv"), os.path.join(args.out, f"{name}-test.csv")
        write_csv(ptr, xtr, yy[tr])
        write_csv(pte, xte, yy[te])
        xtr, ytr = read_csv(ptr)
        xte, yte = read_csv(pte)
        for sid, sname in solvers:
            eps = args.eps_primal if sid == 2 else args.eps
            t_ll, a_ll, cap_ll = time_liblinear(xtr, ytr, xte, yte, sid, args.c, eps, args.bias, args.reps)
            t_us, a_us, cap_us = time_ours(args.bin, ptr, pte, sid, args.c, eps, args.bias, args.reps, args.seed)
            t_1t, _, _ = time_ours(args.bin, ptr, pte, sid, args.c, eps, args.bias, args.reps, args.seed, 1)
            f_ll = " cap" if cap_ll else ""
            f_us = " cap" if cap_us else ""
            print(f"| {name} | {xtr.shape[1]} | -s {sid} {sname} | {1e3 * t_ll:.2f}{f_ll} | {1e3 * t_us:.2f}{f_us} |"
                  f" {t_us / t_ll:.2f} | {1e3 * t_1t:.2f} | {t_1t / t_ll:.2f} | {100 * a_ll:.2f} | {100 * a_us:.2f} |",
                  flush=True)


if __name__ == "__main__":
    main()
