"""Where ``render_mode="human"`` shows the environment's frames: a window, a notebook cell, or nowhere (refused).

Gymnasium's ``human`` mode shows every frame as the episode runs, at the environment's ``render_fps``, and
``render()`` returns nothing. Which screen there is decides how:

* a display and an interactive matplotlib backend (Tk, Qt, GTK, macOS...): one window, its image replaced at
  every frame (``plt.pause`` keeps the window responsive and paces the frames);
* a Jupyter kernel (no window, but a page that shows images): one image in the cell's output, replaced in place;
* neither (a headless server, CI, a terminal over SSH): there is nothing to show on, so ``human`` is refused
  when the environment is made, with the alternative: ``rgb_array`` returns the frames to save or show.

The frame itself is the ``rgb_array`` image (:class:`~satplanner.world.raster.HexRaster`), so both modes
draw the same picture; ``human`` adds only the cost of putting it on the screen.
"""

from __future__ import annotations

import io
import sys
import time
from typing import Any

import numpy as np

HEADLESS = (
    "render_mode='human' needs a screen: a display with an interactive matplotlib backend, or a Jupyter "
    "notebook; there is neither here. Use render_mode='rgb_array' and save or show the frames render() returns."
)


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
            raise ValueError(HEADLESS)
        self.shown: Any = None
        """The window's image (``AxesImage``) or the notebook's display handle, once a frame is shown."""

    def show(self, frame: np.ndarray, fps: float) -> None:
        """Put ``frame`` (rows, columns, 3 uint8) on the screen in place of the last one, then wait ``1 / fps`` s."""
        if self.where == "window":
            self._to_window(frame, 1.0 / fps)
        else:
            self._to_notebook(frame)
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
