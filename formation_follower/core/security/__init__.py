"""Trust in the formation's inputs: who may publish on the topics a node reads (the graph
watch's decision) and whether what a member says about itself is plausible.

Imports only from ``core``; the rclpy side is ``nodes/graph_watch.py``.
"""
