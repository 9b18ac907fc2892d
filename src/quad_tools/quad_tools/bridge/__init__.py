"""Live views of a running graph for outside viewers: the Foxglove WebSocket bridge (foxglove.py).

This package file imports nothing heavy: the CLI's parser reads the defaults here without
loading rclpy or the Foxglove SDK.
"""

from __future__ import annotations

DEFAULT_PORT = 8765  # foxglove_bridge's, which Foxglove and Lichtblick offer first
WHAT = "Foxglove bridge"  # how a port error names this server
