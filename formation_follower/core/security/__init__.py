"""Trust in the formation's inputs: who may publish on the topics a node reads, and whether
what a member says about itself is plausible (the rclpy side: ``nodes/graph_watch.py``)."""
