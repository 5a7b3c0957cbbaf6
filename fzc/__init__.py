"""fzc: a declarative fuzzy-rule language and compiler.

    import fzc
    m = fzc.load("rules/flc2.fz")
    k = m.compile()            # k(x), k.batch(X), k.inputs, k.outputs
    for p in m.parameters(): ...
    text = m.write_back({"flc2.rule.1.alpha1": 0.9})
"""

__version__ = "0.1.0"

__all__ = ["load", "load_text", "Module", "FzError", "Diagnostic", "__version__"]

# The names above are imported when first used (PEP 562), so that `import fzc` costs
# nothing until they are: the `fzc` command (fzc/entry.py) can then catch Ctrl-C from
# its first instruction, before numpy and lark load.
_HOME = {"load": "module", "load_text": "module", "Module": "module",
         "FzError": "errors", "Diagnostic": "errors"}


def __getattr__(name):
    if name in _HOME:
        import importlib

        value = getattr(importlib.import_module(f".{_HOME[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'fzc' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
