"""Helpers that know no machine: one-line messages, safe output files, recycled
output memory, memory checks, the cores, progress, safe reading of input files, TOML text."""

#: The submodules, each imported on first use as an attribute.
SUBMODULES = ("display", "files", "memory", "outputs", "parallel", "progress", "reading",
              "toml_text")


def __getattr__(name: str):
    """A submodule as an attribute, imported on first use."""
    import importlib
    if name in SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
