"""What ``fly --view`` asks for: the ports, and how long to serve after the flight (no Rerun import here)."""

from __future__ import annotations

from dataclasses import dataclass

WEB_PORT = 9090  # Rerun's own defaults
GRPC_PORT = 9876


@dataclass(frozen=True)
class ViewPlan:
    web_port: int = WEB_PORT
    grpc_port: int = GRPC_PORT
    linger: float | None = None  # wall s to serve after the flight; None: until Ctrl-C
