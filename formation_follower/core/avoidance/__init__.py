"""Collision avoidance: the peers heard, buffered Voronoi cells, the safety stage."""
