"""The neutral engine model every foreign format is read into and written from.

FLL, FIS and FCL differ in spelling, not in what they describe: an engine of
input and output variables with terms, and rule blocks with operator settings.
So each reader turns its text into an `Engine` (this module), and one
converter (`to_ir`) turns an Engine into `.fz` IR; each writer prints an
Engine that `from_ir` built. The model speaks fuzzylite: term kinds, norms
and defuzzifiers are fuzzylite class names with fuzzylite's parameter order
(`Linear` keeps its constant last, `Gaussian` is mean then deviation), so the
FIS and FCL readers translate their own names into these.

Every element remembers where it was read (`Pos`: 1-based line and column in
the foreign file), so that what `.fz` cannot express is reported at the place
in the foreign file that says it.
"""

from __future__ import annotations

import contextlib
import math
import sys
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple, Union

# The formats' rule conditions are binary trees, so `a or b or ...` of n terms nests n
# deep, and the readers and writers recurse: room for conditions of thousands of terms.
DEPTH = 8000


@contextlib.contextmanager
def room_to_nest(depth: int = DEPTH):
    """Python's recursion limit raised to `depth` inside the block, then put back."""
    old = sys.getrecursionlimit()
    sys.setrecursionlimit(max(old, depth))
    try:
        yield
    finally:
        sys.setrecursionlimit(old)


@dataclass(frozen=True)
class Pos:
    """A place in a foreign file: 1-based line and column, and how wide."""

    line: int = 0
    col: int = 0
    width: int = 1


NOWHERE = Pos()


@dataclass
class Term:
    """`name Kind params...` (fuzzylite class name and parameter order).

    `formula` holds a Function term's text; `height` the optional last
    parameter fuzzylite allows on most kinds (1 when not written).
    """

    name: str
    kind: str
    params: List[float] = field(default_factory=list)
    height: float = 1.0
    formula: Optional[str] = None
    pos: Pos = NOWHERE
    origin: object = None  # the .fz term it came from (export), for messages


@dataclass
class Variable:
    """An input or output variable. Output-only fields are ignored on inputs.

    Norm and defuzzifier fields hold fuzzylite class names or None ("none").
    `where` maps a setting's key (range, lock-range, ...) to where it was read.
    """

    name: str
    role: str  # "input" | "output"
    lo: float = -math.inf
    hi: float = math.inf
    terms: List[Term] = field(default_factory=list)
    description: Optional[str] = None
    enabled: bool = True
    lock_range: bool = False
    default: float = math.nan
    lock_previous: bool = False
    aggregation: Optional[str] = None
    defuzzifier: Optional[str] = None
    resolution: Optional[int] = None          # integral defuzzifiers; None: not written
    weighted_type: Optional[str] = None       # Automatic | TakagiSugeno | Tsukamoto
    pos: Pos = NOWHERE
    where: Dict[str, Pos] = field(default_factory=dict)
    origin: object = None  # the .fz declaration it came from (export), for messages

    def at(self, key: str) -> Pos:
        return self.where.get(key, self.pos)


# ---------------------------------------------------------------- rules
# An antecedent is a tree of these; `Prop` is `var is [hedges] term` (term
# None for `var is any`).


@dataclass
class Prop:
    var: str
    hedges: Tuple[str, ...]
    term: Optional[str]
    pos: Pos = NOWHERE
    term_pos: Pos = NOWHERE


@dataclass
class Op:
    op: str  # "and" | "or"
    left: "Node"
    right: "Node"
    pos: Pos = NOWHERE


@dataclass
class Not:
    """`NOT (...)` / `NOT x IS t` (FCL); fuzzylite has only the `not` hedge."""

    operand: "Node"
    pos: Pos = NOWHERE


@dataclass
class Group:
    """Parentheses as written."""

    inner: "Node"
    pos: Pos = NOWHERE


Node = Union[Prop, Op, Not, Group]


@dataclass
class Rule:
    antecedent: Node
    consequents: List[Prop]
    weight: Optional[float] = None  # None: not written (1)
    pos: Pos = NOWHERE
    weight_pos: Pos = NOWHERE
    label: Optional[str] = None    # FCL `RULE 1:`; FLL and FIS have none
    origin: object = None          # the .fz rule it came from (export), for messages


@dataclass
class RuleBlock:
    name: str = ""
    description: Optional[str] = None
    enabled: bool = True
    conjunction: Optional[str] = None
    disjunction: Optional[str] = None
    implication: Optional[str] = None
    activation: Optional[str] = "General"
    activation_params: str = ""
    aggregation: Optional[str] = None  # FCL's ACCU inside a RULEBLOCK (IEC 61131-7)
    rules: List[Rule] = field(default_factory=list)
    pos: Pos = NOWHERE
    where: Dict[str, Pos] = field(default_factory=dict)
    origin: object = None

    def at(self, key: str) -> Pos:
        return self.where.get(key, self.pos)


@dataclass
class Engine:
    name: str = ""
    description: Optional[str] = None
    inputs: List[Variable] = field(default_factory=list)
    outputs: List[Variable] = field(default_factory=list)
    blocks: List[RuleBlock] = field(default_factory=list)
    pos: Pos = NOWHERE
    fmt: str = "fll"  # the format it was read from
    notes: List[Tuple[str, Pos]] = field(default_factory=list)  # the reader's warnings

    def variable(self, name: str) -> Optional[Variable]:
        for v in self.inputs + self.outputs:
            if v.name == name:
                return v
        return None


# ---------------------------------------------------------------- names
# fuzzylite class names <-> .fz setting words (docs/semantics.md).

TNORMS = {
    "AlgebraicProduct": "product",
    "Minimum": "min",
    "BoundedDifference": "bounded_difference",
    "DrasticProduct": "drastic_product",
    "EinsteinProduct": "einstein_product",
    "HamacherProduct": "hamacher_product",
    "NilpotentMinimum": "nilpotent_min",
}

SNORMS = {
    "Maximum": "max",
    "AlgebraicSum": "probor",
    "BoundedSum": "bounded_sum",
    "DrasticSum": "drastic_sum",
    "EinsteinSum": "einstein_sum",
    "HamacherSum": "hamacher_sum",
    "NilpotentMaximum": "nilpotent_max",
    "NormalizedSum": "normalized_sum",
    "UnboundedSum": "unbounded_sum",
}

INTEGRAL = {
    "Centroid": "centroid",
    "Bisector": "bisector",
    "LargestOfMaximum": "largest_of_maximum",
    "MeanOfMaximum": "mean_of_maximum",
    "SmallestOfMaximum": "smallest_of_maximum",
}

WEIGHTED = {
    "WeightedAverage": "weighted_average",
    "WeightedSum": "weighted_sum",
}

ACTIVATIONS = ("General", "First", "Last", "Highest", "Lowest", "Proportional", "Threshold")
HEDGES = ("not", "very", "somewhat", "extremely", "seldom", "any")

# the default resolution of fuzzylite's integral defuzzifiers (pyfuzzylite 8)
DEFAULT_RESOLUTION = 1000


def invert(table: Dict[str, str]) -> Dict[str, str]:
    return {v: k for k, v in table.items()}


# term kinds: fuzzylite class -> (.fz kind, number of parameters before the
# optional height). Linear, Discrete, Function and Constant are special.
TERM_KINDS: Dict[str, Tuple[Optional[str], int]] = {
    "Bell": ("bell", 3),
    "Binary": ("binary", 2),
    "Concave": ("concave", 2),
    "Cosine": ("cosine", 2),
    "Gaussian": ("gaussian", 2),
    "GaussianProduct": ("gaussian_product", 4),
    "PiShape": ("pishape", 4),
    "Ramp": ("ramp", 2),
    "Rectangle": ("rectangle", 2),
    "SemiEllipse": ("semiellipse", 2),
    "Sigmoid": ("sigmoid", 2),
    "SigmoidDifference": ("sigmoid_difference", 4),
    "SigmoidProduct": ("sigmoid_product", 4),
    "Spike": ("spike", 2),
    "SShape": ("sshape", 2),
    "Trapezoid": ("trapezoid", 4),
    "Triangle": ("triangle", 3),
    "ZShape": ("zshape", 2),
    "Arc": ("arc", 2),
    "Constant": ("constant", 1),
    "Linear": ("linear", -1),
    "Discrete": ("discrete", -1),
    "Function": (None, -1),
}

def split_height(cls: str, vals: List[float]) -> Tuple[List[float], float, int]:
    """A term's values as (parameters, height, expected parameter count): a trailing
    value past the kind's count (an odd one for Discrete) is the height, else 1.
    The count is -1 for kinds that take any number."""
    _, n = TERM_KINDS[cls]
    vals = list(vals)
    height = 1.0
    if cls == "Discrete" and len(vals) % 2:
        height = vals.pop()
    elif n > 0 and cls != "Constant" and len(vals) == n + 1:
        height = vals.pop()
    return vals, height, n


FZ_KINDS = {fz: fl for fl, (fz, _) in TERM_KINDS.items() if fz is not None}
