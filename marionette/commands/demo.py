"""`marionette demo`: the main job on the simulated default, no hardware needed."""
from __future__ import annotations

import typer

from rig import humanoid


def register(app: typer.Typer) -> None:
    app.command("demo")(demo)


def demo():
    """Show the default humanoid: its joint tree and a rest-pose summary."""
    from .rig import _tree_lines

    skel = humanoid(1)
    print("\n".join(_tree_lines(skel)))
    print(" ".join(f"{k}={v}" for k, v in skel.rest_pose_summary().items()))
