"""Where ``render_mode="human"`` shows the environment's frames: a window, a notebook cell, or nowhere (headless).

Gymnasium's ``human`` mode shows every frame as the episode runs, at the environment's ``render_fps``, and
``render()`` returns nothing. Which screen there is decides how:

* a display and an interactive matplotlib backend (Tk, Qt, GTK, macOS...): one window, its image replaced at
  every frame (``plt.pause`` keeps the window responsive and paces the frames);
* a Jupyter kernel (no window, but a page that shows images): one image in the cell's output, replaced in place;
* neither (a headless server, CI, a terminal over SSH): there is nothing to show on, so no frame is drawn or
  shown and none is waited for, and one logged warning per process says so and names the alternative
  (``rgb_array`` returns the frames to save or show). The environment still works, so a script written at a
  desk runs unchanged on a server, and Gymnasium's ``check_env``, which makes the environment in every
  declared render mode, passes headless.

The frame itself is the ``rgb_array`` image (:class:`~satplanner.world.raster.HexRaster`), so both modes
draw the same picture; ``human`` adds only the cost of putting it on the screen.
"""

from __future__ import annotations

import functools
import io
import logging
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

HEADLESS = (
    "render_mode='human' shows nothing here: there is no screen (no display with an interactive matplotlib "
    "backend, no Jupyter notebook). Use render_mode='rgb_array' to save or show the frames render() returns."
)


@functools.cache
def _say_headless() -> None:
    """Log :data:`HEADLESS`, once per process however many environments are made."""
    logging.getLogger(__name__).warning(HEADLESS)


def screen() -> str:
    """``"window"``, ``"notebook"`` or ``""`` (none): where ``human`` frames can be shown in this process."""
    import matplotlib.pyplot as plt
    from matplotlib.backends import BackendFilter, backend_registry

    if plt.get_backend().lower() in backend_registry.list_builtin(BackendFilter.INTERACTIVE):
        return "window"
    ipython = sys.modules.get("IPython")
    shell = ipython.get_ipython() if ipython is not None else None
    return "notebook" if getattr(shell, "kernel", None) is not None else ""


class HumanView:
    """Shows frames one after the other on this process's screen (module docstring)."""

    def __init__(self) -> None:
        self.where = screen()
        if not self.where:
            _say_headless()
        self.shown: Any = None
        """The window's image (``AxesImage``) or the notebook's display handle, once a frame is shown."""

    def show(self, draw: Callable[[], np.ndarray], fps: float) -> None:
        """Put the frame ``draw`` returns (rows, columns, 3 uint8) on the screen in place of the last one, then wait
        ``1 / fps`` s; without a screen, nothing (not even the drawing)."""
        if self.where == "window":
            self._to_window(draw(), 1.0 / fps)
        elif self.where == "notebook":
            self._to_notebook(draw())
            time.sleep(1.0 / fps)

    def _to_window(self, frame: np.ndarray, interval: float) -> None:
        import matplotlib.pyplot as plt

        if self.shown is None or self.shown.get_array().shape != frame.shape:  # first frame, or a new map's size
            figure = plt.figure("satplanner HexNav") if self.shown is None else self.shown.figure
            figure.clf()
            axes = figure.add_subplot()
            axes.set_axis_off()
            self.shown = axes.imshow(frame)
            plt.show(block=False)
        else:
            self.shown.set_data(frame)
        plt.pause(interval)  # draws, runs the window's events, and paces the frames

    def _to_notebook(self, frame: np.ndarray) -> None:
        from IPython.display import Image, display
        from matplotlib.image import imsave

        png = io.BytesIO()
        imsave(png, frame, format="png")
        image = Image(data=png.getvalue())
        if self.shown is None:
            self.shown = display(image, display_id=True)
        else:
            self.shown.update(image)

    def close(self) -> None:
        """Close the window, if one was opened."""
        if self.where == "window" and self.shown is not None:
            import matplotlib.pyplot as plt

            plt.close(self.shown.figure)
        self.shown = None
