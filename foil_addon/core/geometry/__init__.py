"""Mesh geometry with no simulation in it: vectors, topology tables, closest points and distances,
exact predicates and triangle-triangle tests, self-intersection, winding numbers, quality
measures, and how k-d trees are built and queried.
"""
