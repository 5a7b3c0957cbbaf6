"""fzc: a declarative fuzzy-rule language and compiler.

    import fzc
    m = fzc.load("rules/flc2.fz")
    k = m.compile()            # k(x), k.batch(X), k.inputs, k.outputs
    for p in m.parameters(): ...
    text = m.write_back({"flc2.rule.1.alpha1": 0.9})
"""

__version__ = "0.1.0"

from .errors import Diagnostic, FzError
from .module import Module, load, load_text

__all__ = ["load", "load_text", "Module", "FzError", "Diagnostic", "__version__"]
