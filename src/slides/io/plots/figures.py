"""The figure basics every plot uses: pyplot on the Agg backend, and the atomic save.

Every plot is written by :func:`save_figure`: the format follows the extension
(:data:`slides.io.outputs.PLOT_SUFFIXES`: ``.png``, ``.pdf``, ``.svg``) and the file is
written atomically (:func:`slides.files.atomic_open`), so a failed write leaves an
existing file intact.
"""

from __future__ import annotations

from pathlib import Path


def pyplot():
    """``matplotlib.pyplot`` on the non-interactive Agg backend (imported on first use);
    a bad ``MPLBACKEND`` is one line (:func:`slides.io.outputs.check_plotting`)."""
    from slides.io.outputs import check_plotting

    return check_plotting()


def save_figure(fig, path, *, dpi: int = 110) -> Path:
    """Lay out, write ``fig`` atomically and close it; returns the path.

    The format is the extension's (``.png``, ``.pdf``, ``.svg``; 110 dpi for PNG). A
    name without a supported extension is an :class:`~slides.errors.OutputFileError`
    (commands check it before any work with :func:`slides.io.outputs.check_plot`).
    """
    from slides.errors import OutputFileError
    from slides.files import atomic_open
    from slides.io.outputs import PLOT_SUFFIXES

    plt = pyplot()
    path = Path(path)
    try:
        suffix = path.suffix.lower()
        if suffix not in PLOT_SUFFIXES:
            raise OutputFileError(
                f"expected a file name ending in {' or '.join(PLOT_SUFFIXES)}", source=str(path)
            )
        fig.tight_layout()
        try:
            with atomic_open(path, "wb") as f:
                fig.savefig(f, format=suffix[1:], dpi=dpi)
        except OSError as exc:
            raise OutputFileError(f"cannot write ({exc.strerror})", source=str(path)) from None
    finally:
        plt.close(fig)
    return path
