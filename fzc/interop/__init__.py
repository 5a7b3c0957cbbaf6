"""Import and export of other tools' controllers: FuzzyLite FLL, MATLAB FIS, IEC 61131-7 FCL.

    from fzc import interop
    got = interop.import_text(fll_text, "tipper.fll")   # .text is formatted .fz
    out = interop.export_text(fz_text, "fll")            # .text is FLL

Every foreign file is read into one engine model (model.py), which becomes
one `.fz` system (to_ir.py); export goes the other way (from_ir.py). What a
format or `.fz` cannot carry is an FzError naming it at its place, never a
silent approximation; docs/interop.md has the table.
"""

from .exports import Exported, export_text
from .imports import FORMATS, Imported, detect_format, import_text, read_engine

__all__ = ["FORMATS", "Exported", "Imported", "detect_format", "export_text", "import_text",
           "read_engine"]
