"""Shared pieces of the viewer tests: a recording read back with Rerun's own reader."""

from __future__ import annotations

import rerun as rr


def rrd_table(rrd, entity: str):
    """The rows of ``entity`` in the recording ``rrd`` on its ``sim`` timeline (Arrow)."""
    with rr.server.Server(datasets={"run": [str(rrd)]}) as server:
        client = server.client()  # kept: the reader needs the client and dataset alive
        dataset = client.get_dataset("run")
        return dataset.filter_contents([entity]).reader(index="sim").to_arrow_table()
