"""The operator view's HTTP server (standard library only): the page and a live stream.

Routes:

=================  ==========================================================================
``/``              the page (``static/index.html``; ``/view.js``, ``/view.css`` beside it)
``/config.json``   the machine's lengths (from the model), the level names, the STALE limit
``/state.json``    one snapshot of :class:`~tipover_predictor.view.state.ViewState`
``/events``        Server-Sent Events: a snapshot every :data:`STREAM_PERIOD_S`, for as long
                   as the client stays connected
=================  ==========================================================================

Every client gets a thread of its own (:class:`~http.server.ThreadingHTTPServer`), so one
stream never holds up another. The stream sends even when nothing new arrived: the page tells a
silent predictor (``margin_seq`` stops, ``margin_age_s`` grows) from a dead server (no events).
"""

from __future__ import annotations

import json
import threading
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib.resources import files
from typing import Any

from tipover_core.alerts import AlertLevel
from tipover_predictor.view.geometry import machine_description
from tipover_predictor.view.state import STALE_AFTER_S, ViewState

STREAM_PERIOD_S = 0.1
"""Period of the event stream [s]: 10 Hz is smooth to the eye and cheap on two cores."""

_STATIC = {
    "/": ("index.html", "text/html; charset=utf-8"),
    "/index.html": ("index.html", "text/html; charset=utf-8"),
    "/view.js": ("view.js", "text/javascript; charset=utf-8"),
    "/view.css": ("view.css", "text/css; charset=utf-8"),
}


class ViewServer(ThreadingHTTPServer):
    """The HTTP server of one view; ``port=0`` picks a free port (see :attr:`url`).

    Args:
        state: what the page shows.
        host: address to listen on (loopback by default: the view has no authentication).
        port: TCP port, 0 for any free one.
        namespace: the ROS namespace the view listens in, shown on the page.
    """

    daemon_threads = True  # a stream still open must not keep the process alive
    block_on_close = False

    def __init__(self, state: ViewState, host: str = "127.0.0.1", port: int = 8080,
                 namespace: str = "/") -> None:  # fmt: skip
        """Bind the socket (raises ``OSError`` if the port is taken)."""
        super().__init__((host, port), _Handler)
        self.state = state
        self.closing = threading.Event()
        self.config = {
            "machine": machine_description(state.model),
            "levels": [level.name for level in AlertLevel],
            "stale_after_s": STALE_AFTER_S,
            "stream_period_s": STREAM_PERIOD_S,
            "namespace": namespace,
        }

    @property
    def url(self) -> str:
        """The page's address, with the port actually bound."""
        host, port = self.server_address[:2]
        return f"http://{host}:{port}/"

    def start(self) -> threading.Thread:
        """Serve in a daemon thread; returns it."""
        thread = threading.Thread(target=self.serve_forever, name="tipover-view-http", daemon=True)
        thread.start()
        return thread

    def stop(self) -> None:
        """End the streams and the serving loop, close the socket."""
        self.closing.set()
        self.shutdown()
        self.server_close()


class _Handler(BaseHTTPRequestHandler):
    server: ViewServer
    protocol_version = "HTTP/1.1"

    def log_message(self, format: str, *args: Any) -> None:
        """Quiet: a 10 Hz stream would fill the terminal."""

    def _send(self, body: bytes, content_type: str) -> None:
        self.send_response(HTTPStatus.OK)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(body)

    def _json(self, data: Any) -> None:
        self._send(json.dumps(data, allow_nan=False).encode(), "application/json")

    def do_GET(self) -> None:
        """Serve one route (404 for any other)."""
        path = self.path.split("?", 1)[0]
        if path in _STATIC:
            name, content_type = _STATIC[path]
            body = files("tipover_predictor.view").joinpath("static", name).read_bytes()
            self._send(body, content_type)
        elif path == "/config.json":
            self._json(self.server.config)
        elif path == "/state.json":
            self._json(self.server.state.snapshot())
        elif path == "/events":
            self._stream()
        else:
            self.send_error(HTTPStatus.NOT_FOUND)

    def _stream(self) -> None:
        self.send_response(HTTPStatus.OK)
        self.send_header("Content-Type", "text/event-stream")
        self.send_header("Cache-Control", "no-store")
        self.send_header("Connection", "close")  # no length: the stream ends the connection
        self.end_headers()
        self.close_connection = True
        closing = self.server.closing
        try:
            while not closing.is_set():
                data = json.dumps(self.server.state.snapshot(), allow_nan=False)
                self.wfile.write(f"data: {data}\n\n".encode())
                self.wfile.flush()
                closing.wait(STREAM_PERIOD_S)
        except ConnectionError:  # broken pipe, reset, aborted
            return  # the page went away: its thread ends here
