"""The TOML reader: the standard library's `tomllib` (Python 3.11+), else `tomli`,
the package it was taken from, with the same API and messages (Python 3.10)."""

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

__all__ = ["tomllib"]
