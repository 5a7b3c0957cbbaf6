"""The paper's two TSK controllers written for the peers fzc is measured against:
plain numpy, pyfuzzylite 8 and simpful, each built from a parameter vector in
fzc's order (module.parameters()), so every implementation computes the same
function and the benchmark can check that they agree.

The paper's Gaussian is exp(-(x - c)^2 / w^2); fuzzylite's and simpful's are
exp(-(x - c)^2 / (2 sd^2)), so sd = w / sqrt(2). Outputs are clipped to their
ranges, as the .fz files say (fuzzylite: lock_range; the others: np.clip).
"""

import math

import numpy as np

from handwritten import _READS, _SIGN, _SOURCE, arrays_avoid, arrays_flc2

FLC2_INPUTS = ("D1", "Dn", "v1", "vn", "dD")
FLC2_RANGES = ((0, 500), (0, 500), (0.5, 1.5), (0.5, 1.5), (-500, 0))
AVOID_INPUTS = tuple(f"L{i}" for i in range(1, 8))
AVOID_RANGES = ((0, 80),) * 7


# ---------------------------------------------------------------- numpy

def numpy_flc2(theta):
    C, S, Z = arrays_flc2(theta)

    def f(X):
        X = np.atleast_2d(X)
        q = np.zeros((X.shape[0], C.shape[1]))
        for j in range(5):
            t = (X[:, j, None] - C[j]) / S[j]
            q += t * t
        w = np.exp(-q)
        den = w.sum(axis=1)
        with np.errstate(all="ignore"):
            Y = (w @ Z) / den[:, None]
        return np.where(den[:, None] == 0, np.nan, np.clip(Y, 0.5, 1.5))
    return f


def numpy_avoid(theta):
    C, S, K = arrays_avoid(theta)

    def f(X):
        X = np.atleast_2d(X)
        num = np.zeros(X.shape[0])
        den = np.zeros(X.shape[0])
        for r in range(15):
            q = _SOURCE[r]
            xs = X[:, _READS[r]]
            t = (xs - C[q]) / S[q]
            w = np.exp(-np.sum(t * t, axis=1))
            num += w * (K[q, 0] + xs @ K[q, 1:]) * _SIGN[r]
            den += w
        with np.errstate(all="ignore"):
            y = num / den
        return np.where(den == 0, np.nan, np.clip(y, -90, 90))[:, None]
    return f


# ---------------------------------------------------------------- pyfuzzylite 8

def _fl_engine(name, inputs, ranges, sets, outputs, rules):
    import fuzzylite as fl

    eng = fl.Engine(name=name)
    eng.input_variables = [
        fl.InputVariable(name=n, minimum=lo, maximum=hi,
                         terms=[fl.Gaussian(t, c, w / math.sqrt(2)) for t, c, w in ts])
        for n, (lo, hi), ts in zip(inputs, ranges, sets)]
    eng.output_variables = [
        fl.OutputVariable(name=n, minimum=lo, maximum=hi, lock_range=True, default_value=math.nan,
                          defuzzifier=fl.WeightedAverage(), terms=terms)
        for n, lo, hi, terms in outputs]
    eng.rule_blocks = [fl.RuleBlock(name="rules", conjunction=fl.AlgebraicProduct(),
                                    implication=fl.AlgebraicProduct(), activation=fl.General())]
    eng.rule_blocks[0].rules = [fl.Rule.create(text, eng) for text in rules]
    return eng


def fuzzylite_flc2(theta):
    import fuzzylite as fl

    C, S, Z = arrays_flc2(theta)
    R = C.shape[1]
    sets = [[(f"r{r + 1}", C[j, r], S[j, r]) for r in range(R)] for j in range(5)]
    outs = [(n, 0.5, 1.5, [fl.Constant(name=f"r{r + 1}", value=Z[r, k]) for r in range(R)])
            for k, n in enumerate(("alpha1", "alphan"))]
    rules = [" and ".join(f"{n} is r{r + 1}" for n in FLC2_INPUTS).join(["if ", " then "]) +
             f"alpha1 is r{r + 1} and alphan is r{r + 1}" for r in range(R)]
    return _FuzzyliteKernel(_fl_engine("flc2", FLC2_INPUTS, FLC2_RANGES, sets, outs, rules))


def fuzzylite_avoid(theta):
    import fuzzylite as fl

    C, S, K = arrays_avoid(theta)
    shared = [(f"t{q}_{j}", C[q, j], S[q, j]) for q in range(10) for j in range(3)]
    terms, rules = [], []
    for r in range(15):
        q = _SOURCE[r]
        coefs = [0.0] * 8
        for j in range(3):
            coefs[_READS[r, j]] = K[q, j + 1] * _SIGN[r]
        coefs[7] = K[q, 0] * _SIGN[r]
        terms.append(fl.Linear(name=f"z{r}", coefficients=coefs))
        cond = " and ".join(f"{AVOID_INPUTS[_READS[r, j]]} is t{q}_{j}" for j in range(3))
        rules.append(f"if {cond} then theta is z{r}")
    eng = _fl_engine("avoid", AVOID_INPUTS, AVOID_RANGES, [shared] * 7,
                     [("theta", -90.0, 90.0, terms)], rules)
    for t in terms:
        t.engine = eng
    return _FuzzyliteKernel(eng)


class _FuzzyliteKernel:
    """A pyfuzzylite engine behind the f(X) -> (N, n_out) interface."""

    def __init__(self, engine):
        self.engine = engine

    def __call__(self, X):
        X = np.atleast_2d(X)
        self.engine.input_values = X
        self.engine.process()
        return np.atleast_2d(self.engine.output_values).reshape(X.shape[0], -1)


# ---------------------------------------------------------------- simpful

def _simpful(inputs, ranges, sets, rules, outputs, functions):
    import simpful as sf

    FS = sf.FuzzySystem(show_banner=False, verbose=False, operators=["AND_PRODUCT"])
    for n, (lo, hi), ts in zip(inputs, ranges, sets):
        fsets = [sf.FuzzySet(function=sf.Gaussian_MF(c, w / math.sqrt(2)), term=t) for t, c, w in ts]
        FS.add_linguistic_variable(n, sf.LinguisticVariable(fsets, universe_of_discourse=[lo, hi]))
    for name, value in functions:
        if isinstance(value, str):
            FS.set_output_function(name, value)
        else:
            FS.set_crisp_output_value(name, value)
    FS.add_rules(rules)
    names = [n for n, _, _ in outputs]
    bounds = {n: (lo, hi) for n, lo, hi in outputs}

    def f(X):
        X = np.atleast_2d(X)
        out = np.empty((X.shape[0], len(names)))
        for i, x in enumerate(X):
            for n, v in zip(inputs, x):
                FS.set_variable(n, float(v), verbose=False)
            y = FS.Sugeno_inference(names)
            out[i] = [min(max(y[n], bounds[n][0]), bounds[n][1]) for n in names]
        return out
    return f


def simpful_flc2(theta):
    C, S, Z = arrays_flc2(theta)
    R = C.shape[1]
    sets = [[(f"r{r + 1}", C[j, r], S[j, r]) for r in range(R)] for j in range(5)]
    funcs = [(f"z{k}_{r}", float(Z[r, k])) for r in range(R) for k in range(2)]
    rules = ["IF " + " AND ".join(f"({n} IS r{r + 1})" for n in FLC2_INPUTS) +
             f" THEN (alpha1 IS z0_{r})" for r in range(R)]
    rules += ["IF " + " AND ".join(f"({n} IS r{r + 1})" for n in FLC2_INPUTS) +
              f" THEN (alphan IS z1_{r})" for r in range(R)]
    return _simpful(FLC2_INPUTS, FLC2_RANGES, sets, rules,
                    [("alpha1", 0.5, 1.5), ("alphan", 0.5, 1.5)], funcs)


def simpful_avoid(theta):
    C, S, K = arrays_avoid(theta)
    shared = [(f"t{q}_{j}", C[q, j], S[q, j]) for q in range(10) for j in range(3)]
    funcs, rules = [], []
    for r in range(15):
        q = _SOURCE[r]
        s = _SIGN[r]
        expr = " + ".join([repr(float(K[q, 0] * s))] + [
            f"{float(K[q, j + 1] * s)!r}*{AVOID_INPUTS[_READS[r, j]]}" for j in range(3)])
        funcs.append((f"z{r}", expr))
        cond = " AND ".join(f"({AVOID_INPUTS[_READS[r, j]]} IS t{q}_{j})" for j in range(3))
        rules.append(f"IF {cond} THEN (theta IS z{r})")
    return _simpful(AVOID_INPUTS, AVOID_RANGES, [shared] * 7, rules, [("theta", -90, 90)], funcs)
