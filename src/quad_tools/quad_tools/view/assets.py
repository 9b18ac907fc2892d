"""The Rerun web viewer's files, so that this project serves them itself, on loopback only.

rerun-sdk embeds the viewer (HTML, JS, a 49 MB wasm) in its extension module and serves it with
``rr.serve_web_viewer``, which listens on 0.0.0.0 with no way to choose. So the files are taken
out once: ``python -m quad_tools.view.assets DIR`` runs that server inside a network namespace of
its own (``unshare -rn``, loopback only, reachable from nowhere else), fetches each file, and
writes DIR. The copy is cached per Rerun version under ~/.cache/quadsim.
"""

from __future__ import annotations

import os
import shutil
import socket
import struct
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

import rerun as rr

from quad_tools.errors import CliError

FILES = ("index.html", "re_viewer.js", "re_viewer_bg.wasm", "sw.js", "favicon.ico", "apple-touch-icon.png")
DONE = ".complete"
_SIOCGIFFLAGS, _SIOCSIFFLAGS, _IFF_UP = 0x8913, 0x8914, 0x1


def cache_dir() -> Path:
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "quadsim" / f"rerun-web-{rr.__version__}"


def viewer_assets() -> Path:
    """The directory of the web viewer's files, taken out of rerun-sdk on first use (a few seconds)."""
    target = cache_dir()
    if (target / DONE).is_file():
        return target
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=target.parent) as tmp:
        cmd = ["unshare", "-rn", sys.executable, "-m", "quad_tools.view.assets", tmp]
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        except (OSError, subprocess.TimeoutExpired) as exc:
            raise CliError(f"cannot take the Rerun web viewer out of rerun-sdk: {exc}") from None
        if proc.returncode != 0:
            last = (proc.stderr.strip().splitlines() or ["no output"])[-1]
            raise CliError(f"cannot take the Rerun web viewer out of rerun-sdk (unshare -rn ...): {last}")
        shutil.rmtree(target, ignore_errors=True)
        os.replace(tmp, target)
        os.mkdir(tmp)  # for TemporaryDirectory's clean-up
    return target


def _loopback_up() -> None:
    """``ip link set lo up``, in the fresh namespace (a new one has its loopback down)."""
    import fcntl

    with socket.socket() as sock:
        flags = struct.unpack("16sH", fcntl.ioctl(sock, _SIOCGIFFLAGS, struct.pack("16sH", b"lo", 0))[:18])[1]
        fcntl.ioctl(sock, _SIOCSIFFLAGS, struct.pack("16sH", b"lo", flags | _IFF_UP))


def _extract(out: Path) -> None:
    """Inside the namespace: serve the viewer, fetch its files into ``out``."""
    _loopback_up()
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = int(sock.getsockname()[1])
    rr.serve_web_viewer(web_port=port, open_browser=False, connect_to="rerun+http://127.0.0.1:1/proxy")
    deadline = time.monotonic() + 20
    for name in FILES:
        while True:
            try:
                data = urllib.request.urlopen(f"http://127.0.0.1:{port}/{name}", timeout=20).read()
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.1)
        (out / name).write_bytes(data)
    (out / DONE).write_text(rr.__version__ + "\n")


if __name__ == "__main__":
    _extract(Path(sys.argv[1]))
