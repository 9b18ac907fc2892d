"""Serving a recording: Rerun's gRPC server sink (with a file sink beside it) and the web viewer's page.

Both listen on ``host`` (loopback unless asked). The gRPC server keeps every message logged so a
browser that opens the page late still gets the whole flight; the page is the viewer's own files
(assets.py) from a small HTTP server of ours, since Rerun's listens on every interface.
"""

from __future__ import annotations

import functools
import http.server
import threading
import urllib.parse
from pathlib import Path

import rerun as rr

from quad_tools.errors import CliError
from quad_tools.netports import LOOPBACK, check_distinct, check_free

from .assets import viewer_assets

WEB = "--web-port (the live view's page)"
GRPC = "--grpc-port (the live view's data)"
MEMORY_LIMIT = "2GiB"  # what the gRPC server keeps for late viewers; the oldest is dropped beyond it


def check_ports(web_port: int, grpc_port: int, host: str = LOOPBACK) -> None:
    """Both ports distinct and free: one line naming the option otherwise (before anything starts)."""
    check_distinct([(WEB, web_port), (GRPC, grpc_port)])
    check_free(web_port, WEB, host=host)
    check_free(grpc_port, GRPC, host=host)


def page_url(host: str, web_port: int, grpc_port: int) -> str:
    """The page that opens the viewer on this recording's gRPC server."""
    data = urllib.parse.quote(f"rerun+http://{host}:{grpc_port}/proxy", safe="")
    return f"http://{host}:{web_port}/?url={data}"


class _Handler(http.server.SimpleHTTPRequestHandler):
    extensions_map = {  # noqa: RUF012 (the base class's instance attribute)
        **http.server.SimpleHTTPRequestHandler.extensions_map,
        ".wasm": "application/wasm",  # for WebAssembly.instantiateStreaming
        ".js": "text/javascript",
    }

    def log_message(self, format: str, *args: object) -> None:
        pass  # a page load is dozens of requests: not for fly's output


class WebServer:
    """The viewer's files over HTTP on ``host:port``, from a daemon thread, until ``stop``."""

    def __init__(self, host: str, port: int) -> None:
        handler = functools.partial(_Handler, directory=str(viewer_assets()))
        http.server.ThreadingHTTPServer.allow_reuse_address = True
        try:
            self._httpd = http.server.ThreadingHTTPServer((host, port), handler)
        except OSError as exc:
            raise CliError(f"{WEB}: port {port} on {host} cannot be listened on ({exc.strerror})") from None
        self._httpd.daemon_threads = True
        self._thread = threading.Thread(target=self._httpd.serve_forever, name="quadsim-view-web", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._httpd.shutdown()
        self._httpd.server_close()
        self._thread.join()


def serve_recording(
    rec: rr.RecordingStream, rrd: Path | None, *, host: str, web_port: int, grpc_port: int
) -> WebServer:
    """Serve ``rec`` (its gRPC server and the page), with the .rrd file beside it unless ``rrd`` is None."""
    web = WebServer(host, web_port)  # first: it is the one whose failure leaves nothing to undo
    try:
        grpc = rr.GrpcServerSink(
            bind_ip=host,
            port=grpc_port,
            server_memory_limit=MEMORY_LIMIT,
            cors_allow_origin=[f"http://{host}:{web_port}"],
        )
        if rrd is None:
            rec.set_sinks(grpc)
        else:
            rrd.parent.mkdir(parents=True, exist_ok=True)
            rec.set_sinks(grpc, rr.FileSink(str(rrd)))
    except (RuntimeError, ValueError) as exc:
        web.stop()
        raise CliError(f"{GRPC}: cannot serve on {host}:{grpc_port}: {exc}") from None
    return web


def attach_sinks(
    rec: rr.RecordingStream, rrd: Path, *, serve: bool, host: str, web_port: int, grpc_port: int
) -> WebServer | None:
    """Give ``rec`` its sinks: the .rrd file, and when serving the gRPC server; start the page's server."""
    if not serve:
        rrd.parent.mkdir(parents=True, exist_ok=True)
        rec.set_sinks(rr.FileSink(str(rrd)))
        return None
    return serve_recording(rec, rrd, host=host, web_port=web_port, grpc_port=grpc_port)
