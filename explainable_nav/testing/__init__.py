"""Helpers the tests and the benchmarks share, so that bench/ does not import test/ through
``sys.path``: the floors and grid maps both run on, their independent checks (a plain Dijkstra on
the grid, the scale maps' recomputation along a route) and the ROS graph helpers that start the
nodes and play map_server + RViz.

Development only: installed with the package so that ``python bench/...`` and the tests import it
the same way, but nothing else in the package imports it (the import contract puts it on the top
floor) and no user-facing command uses it.
"""
