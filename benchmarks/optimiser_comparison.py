"""Which optimiser `contour tune` uses: Optuna's random sampler (the old log-uniform
draw), Optuna's TPE and scipy's differential evolution, at the same budget on one
controller, every run through the one runner (tuning.Evaluations: each batch of points
is one round of jobs; DE's population goes through its `workers` map).

    .venv/bin/python benchmarks/optimiser_comparison.py [--controller admittance]
        [--budget 24] [--repeats 3] [--out out/optimiser_comparison]

Prints, per optimiser, the best training score (tuning.score's mean over the thesis
line, lower is better) after each third of the budget, mean and spread over the repeats.
"""

import argparse
import itertools
from pathlib import Path

import numpy as np
import optuna
from scipy.optimize import differential_evolution

from contour_tracking.diagrams.studies import tuning


def traced(evaluate, trace):
    def wrapped(batch, runs, split):
        values = evaluate(batch, runs, split)
        trace.extend(values)
        return values

    return wrapped


def optuna_run(tunable, runs, budget, evaluate, sampler):
    study = tuning.new_study(tunable, sampler)
    tuning.search([tunable], runs, budget, evaluate, studies={tunable.name: study})


def de_run(tunable, runs, budget, evaluate, seed):
    """scipy's DE over the log-scaled box [0, 1]^d, its first member the defaults
    (x0, the centre), population 2·d, as many generations as the budget holds."""
    spans = list(tunable.gains.items())
    samples = itertools.count()

    def point(x):
        return {
            p: float(low * (high / low) ** xi)
            for (p, (low, high)), xi in zip(spans, x, strict=True)
        }

    def mapper(_func, population):
        batch = [(tunable, str(next(samples)), point(x)) for x in population]
        return evaluate(batch, runs, "train")

    size = 2 * len(spans)
    differential_evolution(
        lambda x: 0.0,  # never called: the map scores the population through the runner
        [(0.0, 1.0)] * len(spans),
        popsize=2,
        maxiter=budget // size - 1,
        polish=False,
        tol=0.0,
        seed=seed,
        workers=mapper,
        updating="deferred",
        x0=[0.5] * len(spans),
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--controller", default="admittance")
    parser.add_argument("--budget", type=int, default=24)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", default="out/optimiser_comparison")
    args = parser.parse_args()
    (tunable,) = [t for t in tuning.tunables() if t.name == args.controller]
    runs = tuning.split_runs(None)
    optimisers = {
        "random (Optuna RandomSampler)": lambda ev, r: optuna_run(
            tunable, runs, args.budget, ev, optuna.samplers.RandomSampler(seed=r)
        ),
        "TPE (Optuna TPESampler)": lambda ev, r: optuna_run(
            tunable,
            runs,
            args.budget,
            ev,
            optuna.samplers.TPESampler(
                seed=r, multivariate=True, constant_liar=True, n_startup_trials=tuning.BATCH
            ),
        ),
        "differential evolution (scipy)": lambda ev, r: de_run(tunable, runs, args.budget, ev, r),
    }
    marks = [args.budget // 3, 2 * args.budget // 3, args.budget]
    print(f"{tunable.name}, budget {args.budget}, {args.repeats} repeats; best score after")
    print("| optimiser | " + " | ".join(f"{m} runs" for m in marks) + " |")
    print("|---|" + "---|" * len(marks))
    for i, (name, run) in enumerate(optimisers.items()):
        bests = []
        for r in range(args.repeats):
            trace = []
            out = Path(args.out) / f"{i}-{r}"
            run(
                traced(
                    tuning.Evaluations(out, {"workers": args.workers, "progress": False}), trace
                ),
                r,
            )
            assert len(trace) == args.budget, (name, len(trace))
            bests.append([min(trace[:m]) for m in marks])
        bests = np.array(bests)
        cells = [f"{bests[:, k].mean():.3f} ± {bests[:, k].std():.3f}" for k in range(len(marks))]
        print(f"| {name} | " + " | ".join(cells) + " |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
