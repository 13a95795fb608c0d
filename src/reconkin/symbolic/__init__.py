"""Symbolic work: the engines (SymPy, SymEngine), exact checked simplification,
operation counts, and the paper's Table 3 measured."""

#: The submodules, each imported on first use as an attribute.
SUBMODULES = ("complexity", "complexity_pass", "complexity_report", "engines", "markdown_html", "opcount", "passes", "pointwise", "simplify")


def __getattr__(name: str):
    """A submodule as an attribute, imported on first use."""
    import importlib
    if name in SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
