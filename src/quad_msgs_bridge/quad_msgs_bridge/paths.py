"""Where the project's data files live, in a source tree and in a colcon install."""

from __future__ import annotations

import os
from pathlib import Path

from .errors import ConfigError

CONFIG_ENV = "QUADSIM_CONFIG_DIR"


def config_dir() -> Path:
    """The ``config/`` directory: $QUADSIM_CONFIG_DIR, else the installed share, else the source tree."""
    env = os.environ.get(CONFIG_ENV)
    if env:
        return Path(env)
    # In the source tree (and in an editable or --symlink-install build) this file
    # is src/quad_msgs_bridge/quad_msgs_bridge/paths.py.
    here = Path(__file__).resolve()
    source = here.parents[3] / "config"
    if (source / "vehicles").is_dir():
        return source
    try:
        from ament_index_python.packages import get_package_share_directory

        share = Path(get_package_share_directory("quad_msgs_bridge")) / "config"
        if share.is_dir():
            return share
    except Exception:  # noqa: BLE001 - any failure here just means "not installed with ament"
        pass
    raise ConfigError(f"cannot find the config directory; set {CONFIG_ENV}")


def resolve(kind: str, name_or_path: str, *, suffix: str = ".yaml") -> Path:
    """A bare name (``paper``) looks in ``config/<kind>/``; anything else is a path."""
    candidate = Path(name_or_path)
    if candidate.suffix or os.sep in name_or_path:
        if not candidate.is_file():
            raise ConfigError(f"{candidate}: no such {kind[:-1]} file")
        return candidate
    found = config_dir() / kind / f"{name_or_path}{suffix}"
    if not found.is_file():
        available = sorted(p.stem for p in (config_dir() / kind).glob(f"*{suffix}"))
        raise ConfigError(f"no {kind[:-1]} named {name_or_path!r} (available: {', '.join(available) or 'none'})")
    return found


def default_vehicle() -> Path:
    return resolve("vehicles", "hummingbird")


def workspace_install() -> Path:
    """``ros_ws/install`` of this checkout (built by ``make setup``)."""
    return config_dir().parent / "ros_ws" / "install"
