"""The MuJoCo executor rolling two rolls, its commands run inside one ``sum()``, for an instruction count.

    valgrind --tool=callgrind --toggle-collect=builtin_sum .venv/bin/python benchmarks/mujoco_rolls.py

Collecting only inside ``builtin_sum`` leaves out the imports, the model's build and the robot's settling
and warm-up; ``callgrind_annotate --inclusive=yes`` then gives the executor's instructions (the program
total) and those inside ``mj_step``: their ratio is the executor's cost per step over ``mj_step``'s, free
of the machine's load (``satplanner experiment overhead`` measures the same in CPU time).
Needs ``satplanner[physics]``.
"""

from __future__ import annotations

from satplanner.robot.calibration import gait_model
from satplanner.robot.commands import CableCommand
from satplanner.robot.physics import MujocoActuators


def main() -> None:
    model = gait_model()
    robot = MujocoActuators(model, model.rest(model.robot.equilateral_faces[0]))
    params = robot.robot.params
    commands = [
        CableCommand.for_tip(params, tip.cable, robot.robot.is_equilateral(tip.face))
        for roll in model.rolls(robot.observe().face)[:2]
        for tip in roll.tips
    ]

    def execute(command: CableCommand) -> int:
        robot.execute(command)
        return 0

    sum(map(execute, commands))  # the marker callgrind collects inside


if __name__ == "__main__":
    main()
