"""The package's version, importable without importing the package's rooms."""

__version__ = "0.1.0"
