"""fzc: a declarative fuzzy-rule language and compiler."""
__version__ = "0.1.0"
