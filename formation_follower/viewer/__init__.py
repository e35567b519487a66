"""Watching a formation: a run in Rerun (live in a browser, or a ``.rrd``) and as an MP4.
Rerun (the ``view`` extra) is imported only where a recording is made."""
