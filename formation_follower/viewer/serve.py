"""Rerun, where the viewer needs it: the one import, the recording's sinks (a relay, a
``.rrd`` file) and the web viewer served on 127.0.0.1."""

from __future__ import annotations

import socket
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import quote

#: The one line a run prints when Rerun is missing.
INSTALL_HINT = ("the viewer needs Rerun: pip install 'formation_follower[view]' "
                "(or pip install rerun-sdk)")
#: Rerun's own default web viewer port, used when it is free.
DEFAULT_PORT = 9090
HOST = "127.0.0.1"


class ViewerUnavailableError(RuntimeError):
    """Rerun is not installed."""


def require_rerun():
    """The ``rerun`` module, or :class:`ViewerUnavailableError` (:data:`INSTALL_HINT`)."""
    try:
        import rerun
    except ImportError:
        raise ViewerUnavailableError(INSTALL_HINT) from None
    return rerun


def free_port(preferred: int | None = None) -> int:
    """``preferred`` when nothing listens on it at 127.0.0.1, else a free port."""
    for port in ([preferred] if preferred else []) + [0]:
        with socket.socket() as s:
            try:
                s.bind((HOST, port))
            except OSError:
                continue
            return s.getsockname()[1]
    raise OSError("no free port on 127.0.0.1")


@dataclass(frozen=True)
class Served:
    """Where the web viewer is: ``url`` opens it connected to the run's relay."""

    url: str
    port: int
    relay: str


def open_recording(title: str, *, serve: bool = False, port: int | None = None,
                   rrd: str | Path | None = None, blueprint=None):
    """A Rerun recording stream with its sinks; returns ``(stream, Served or None)``.

    ``serve``: a relay (it keeps everything, so a late browser sees the whole run) and the
    web viewer on ``port`` (default :data:`DEFAULT_PORT` when free); ``rrd``: also this file.
    """
    rr = require_rerun()
    rec = rr.RecordingStream("formation_follower")
    sinks = []
    relay = None
    if serve:
        relay = rr.RelayServerSink(HOST, free_port())
        sinks.append(relay)
    if rrd is not None:
        Path(rrd).parent.mkdir(parents=True, exist_ok=True)
        sinks.append(rr.FileSink(str(rrd)))
    rec.set_sinks(*sinks, default_blueprint=blueprint)
    if blueprint is not None:
        rec.send_blueprint(blueprint)
    rec.send_recording_name(title)
    if relay is None:
        return rec, None
    web = port if port is not None else free_port(DEFAULT_PORT)
    rr.serve_web_viewer(bind_ip=HOST, web_port=web, open_browser=False, connect_to=relay.uri)
    url = f"http://{HOST}:{web}/?url={quote(relay.uri, safe='')}"
    return rec, Served(url, web, relay.uri)
