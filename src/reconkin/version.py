"""The version of reconkin, in a module that imports nothing.

Examples
--------
>>> from reconkin.version import __version__
>>> import reconkin
>>> reconkin.__version__ == __version__
True
"""

__all__ = ["__version__"]

__version__ = "0.1.0"
