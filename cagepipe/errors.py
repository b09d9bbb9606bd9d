"""One error root for the project; every message names the bad input and what is valid."""


class CagepipeError(Exception):
    """Root of every error cagepipe raises on bad input or an impossible request."""


class PolygonError(CagepipeError, ValueError):
    """A polygon's vertices are unusable (too few, not finite, zero area)."""


class FormationError(CagepipeError, ValueError):
    """A finger formation or hand description is invalid."""


class GridError(CagepipeError, ValueError):
    """A C-space grid is invalid, or too small for the object plus the formation."""


class InputFileError(CagepipeError):
    """An input file is missing, unreadable, or not in the expected format."""


class CaptureError(CagepipeError):
    """A capture (MCAP recording) cannot be read or holds no usable data."""


class PlanError(CagepipeError):
    """A grasp plan cannot be made or read."""


class KinematicsError(CagepipeError):
    """A pose is unreachable, or a joint value is outside its limit."""


class OutputError(CagepipeError):
    """An output cannot be written as asked (a non-finite number, an impossible path)."""


class ConfigError(CagepipeError, ValueError):
    """A stage option (config key or its CLI override) has the wrong type or is out of range."""


class PhysicsError(CagepipeError):
    """A physics scene or simulation setting is invalid, or MuJoCo rejects the scene."""


class ResourceLimitError(CagepipeError):
    """A request would need more memory than the budget (a grid, a sweep, a raster, a rate)."""


def one_line(message: object) -> str:
    """`message` (text or an exception) on one line: its lines stripped and joined by '; '
    (parsers such as YAML's give a problem and its place on several)."""
    return "; ".join(line.strip() for line in str(message).splitlines() if line.strip())
