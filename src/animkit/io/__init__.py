"""File formats: one module per format behind ``animkit.io.registry``."""

from animkit.io.registry import Format, formats, load, register, save

__all__ = ["Format", "formats", "load", "register", "save"]
