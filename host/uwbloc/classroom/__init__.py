"""The classroom (seed chapter 4): a teacher, student stations and a web dashboard on a Zenoh bus.

For a controller, the API is a stream of `StationPose`s, each saying its source (mocap or uwb):

    from uwbloc.classroom import PoseClient
    with PoseClient("cf3", teacher="tcp/192.168.1.10:7447", key_file="cf3.key") as poses:
        for pose in poses.poses():
            fly_to(pose.position, pose.source)

or, in the station's own process, `StudentRunner.on_pose(callback)` / `StudentRunner.poses()`.
Nothing below the classroom (pipeline, estimate, link, sim) imports it.
"""
from .client import PoseClient
from .schema import StationPose
from .student import StudentConfig, StudentRunner

__all__ = ["PoseClient", "StationPose", "StudentConfig", "StudentRunner"]
