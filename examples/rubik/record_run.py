"""Record the README's picture of a real run: a plan executed in the simulated cell, as a GIF.

    python examples/rubik/record_run.py [--scramble "R U"] [-o docs/img/rubik-run.gif]

The plan is made and executed as by `manipla rubik run --scramble S --video
FILE`, with a smaller frame and rate so the file stays small.
"""

from __future__ import annotations

import argparse

from manipla.cube import Cube, tables
from manipla.rubik.cell import load_cell
from manipla.rubik.execute.run import execute
from manipla.rubik.execute.world import CellWorld
from manipla.rubik.planfile import plan_to_dict
from manipla.rubik.planner import plan_rubik
from manipla.sim.video import VideoRecorder, Viewpoint


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scramble", default="R U")
    parser.add_argument("-o", "--output", default="docs/img/rubik-run.gif")
    args = parser.parse_args()
    tables.load(progress=False)
    cell = load_cell()
    plan = plan_to_dict(plan_rubik(Cube.from_moves(args.scramble), cell))
    world = CellWorld.build(cell, plan["facelets"])
    recorder = VideoRecorder(args.output, world.scene.model, Viewpoint(tuple(cell.handling_point)), fps=4.0,
                             width=256, height=192)
    result = execute(plan, cell, world=world, observe=lambda w: recorder(w.scene.time, w.scene.data))
    recorder.close()
    print(f"{result.status.value}: {result.reason}; {recorder.frames} frames → {args.output}")


if __name__ == "__main__":
    main()
