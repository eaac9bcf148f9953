"""Clouds and shapes for the tests and the benchmark (never shipped in the extension).

``clouds`` builds the benchmark's analytic and model clouds; ``testshapes`` the meshes they are
sampled from.
"""
