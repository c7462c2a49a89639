"""Figures the server draws (PNG or SVG bytes), shown inline by Jupyter.

The server draws a job's bifurcation diagram or regime map and a point's four panels itself
(crates/plot), so a figure looks the same in a notebook, on the dashboard and in the
reproduction report. A :class:`Figure` is only its bytes and their media type; Jupyter calls
``_repr_png_`` or ``_repr_svg_`` to show one that ends a cell.
"""

from __future__ import annotations

import importlib
import os
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Figure:
    """A figure's bytes as the server sent them.

    Attributes:
        data: The PNG or SVG file's bytes.
        media_type: ``image/png`` or ``image/svg+xml``.
    """

    data: bytes
    media_type: str

    @property
    def format(self) -> str:
        """``png`` or ``svg``."""
        return "svg" if self.media_type == "image/svg+xml" else "png"

    def save(self, path: str | os.PathLike[str]) -> None:
        """Writes the bytes to ``path`` (give it the extension of :attr:`format`)."""
        with open(path, "wb") as out:
            out.write(self.data)

    def show(self) -> None:
        """Displays the figure in a notebook (IPython's display; a no-op without IPython)."""
        try:
            # Imported by name: IPython ships no type information, and is optional.
            shown: Any = importlib.import_module("IPython.display")
        except ImportError:
            return
        if self.format == "svg":
            shown.display(shown.SVG(data=self.data))
        else:
            shown.display(shown.Image(data=self.data, format="png"))

    def _repr_png_(self) -> bytes | None:
        return self.data if self.format == "png" else None

    def _repr_svg_(self) -> str | None:
        return self.data.decode("utf-8") if self.format == "svg" else None
