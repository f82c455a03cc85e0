"""The teacher's web dashboard (seed fig. 4.3 and the room picture): `create_app(teacher)` and
`DashboardServer`, which runs it with uvicorn in a thread of the teacher's process."""
from .app import create_app
from .server import DashboardServer

__all__ = ["DashboardServer", "create_app"]
