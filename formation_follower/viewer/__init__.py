"""Watching a formation: a run shown in Rerun (live in a browser, or as a ``.rrd``
recording) and rendered to an MP4 video.

Layers: imports ``core``, ``sim`` and ``vision`` only; ``nodes/viewer_node.py`` and the
tools import it. Rerun (the ``view`` extra, ``pip install .[view]``) is imported only
where a recording is made (``rerun_scene``, ``serve``): every other module, the video
renderer among them, works without it. docs/viewer.md describes what is shown.
"""
