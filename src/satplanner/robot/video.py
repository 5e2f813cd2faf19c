"""A video of the MuJoCo robot rolling (an animated GIF, rendered headless with EGL).

:class:`GifRecorder` hooks into :class:`~satplanner.robot.physics.MujocoActuators`, renders a
frame every ``every`` simulated seconds from a camera that follows the robot, and writes the
frames with Pillow. Played at ``fps`` frames per second, the video runs ``every · fps`` times
faster than the robot.
"""

from __future__ import annotations

from pathlib import Path

from satplanner.errors import InputError
from satplanner.robot.physics import MujocoActuators


class GifRecorder:
    """Records ``physics`` while it runs; :meth:`save` writes the GIF."""

    def __init__(self, physics: MujocoActuators, every: float = 0.4, size: tuple[int, int] = (320, 240)) -> None:
        mujoco = physics.mujoco_module
        try:
            self.renderer = mujoco.Renderer(physics.mj_model, height=size[1], width=size[0])
        except Exception as exc:  # no usable OpenGL (EGL/OSMesa) on this machine
            raise InputError(f"cannot render a video here ({type(exc).__name__}: {exc}); set MUJOCO_GL") from None
        self.physics = physics
        self.camera = mujoco.MjvCamera()
        self.camera.distance = 4.0 * physics.robot.params.strut_length
        self.camera.elevation = -35.0
        self.camera.azimuth = 120.0
        self.frames: list = []
        physics.frame_every = every
        physics.on_frame = self.capture

    def capture(self) -> None:
        """Render the current state, the camera looking at the robot's centre."""
        self.camera.lookat[:] = self.physics.centre()
        self.renderer.update_scene(self.physics.data, camera=self.camera)
        self.frames.append(self.renderer.render().copy())

    def save(self, out: Path, fps: int = 20) -> int:
        """Write the animated GIF; returns the number of frames."""
        from PIL import Image

        self.physics.on_frame = None
        if not self.frames:
            raise InputError("no frames were recorded")
        images = [Image.fromarray(f) for f in self.frames]
        images[0].save(out, save_all=True, append_images=images[1:], duration=round(1000 / fps), loop=0)
        self.renderer.close()
        return len(images)
