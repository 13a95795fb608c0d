"""Pictures: a machine drawn and animated, its workspace, the plot of a path, and what
the figures share."""

#: The submodules, each imported on first use as an attribute.
SUBMODULES = ("drawing", "figures", "machine_tool", "path_plot", "program_plot",
              "workspace")


def __getattr__(name: str):
    """A submodule as an attribute, imported on first use."""
    import importlib
    if name in SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
