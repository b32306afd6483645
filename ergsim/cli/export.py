"""``ergsim export``: a run log as a ROS 2 bag."""

from __future__ import annotations

from pathlib import Path

import click

from ergsim.cli.common import fail
from ergsim.errors import ErgsimError
from ergsim.log.export import export_ros2


@click.command("export")
@click.argument("log", type=click.Path(path_type=Path, dir_okay=False))
@click.option(
    "--ros2",
    "ros2_dir",
    required=True,
    type=click.Path(path_type=Path, file_okay=False),
    help="Write a ROS 2 bag (rosbag2: metadata.yaml and an MCAP file) into this new folder.",
)
def command(log: Path, ros2_dir: Path) -> None:
    """Export a run log (either format) as a ROS 2 bag: joint states, /tf, /robot_description,
    markers, the ERG's state and clearances (ergsim_msgs), the events (/rosout).

    \b
    Examples:
      ergsim export outputs/exp6_human_follow_reference/exp6_human_follow_reference.mcap --ros2 outputs/exp6_bag
    """
    try:
        result = export_ros2(log, ros2_dir)
    except ErgsimError as error:  # the folder exists, the log cannot be read
        fail(str(error))
    for note in result.notes:
        click.echo(f"note: {note}", err=True)
    counts = ", ".join(f"{topic} {n}" for topic, n in result.counts.items())
    click.echo(f"{result.path}: a ROS 2 bag of {sum(result.counts.values())} messages ({counts})")
