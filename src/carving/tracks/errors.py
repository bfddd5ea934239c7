"""The error of a track that cannot be analysed, and the check for optional dependencies."""

from __future__ import annotations

import importlib
from types import ModuleType

from carving.model.errors import ParameterError


class TrackError(ParameterError):
    """A track that cannot be read or analysed.

    The ``parameter`` is the file's name (or ``"track"``), so that the command line
    prints one line such as ``run.gpx has duplicated timestamps at point 12 (t = 1.2 s)``.

    Attributes
    ----------
    options : tuple of str
        The settings of the analysis (fields of :class:`~carving.tracks.analysis.TrackOptions`,
        e.g. ``"window_s"``) whose values led to the error, where a different value could
        analyse the track; the command line names them by their options (``--window``).
    """

    def __init__(self, parameter: str, requirement: str, options: tuple[str, ...] = ()) -> None:
        super().__init__(parameter, requirement)
        self.options = options


def require(module: str, package: str) -> ModuleType:
    """Import ``module`` of the optional ``package``, or raise a one-line error naming the extra."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise ParameterError(
            "track",
            f"needs {package} to be read: pip install -e '.[tracks]' (or pip install {package})",
        ) from None
