"""Batches: a folder of point files wrapped on one machine or many with Dask, resumable, with a
report (``python -m foil_addon.core batch IN_DIR -o OUT_DIR``; see ``cli``).

- ``discovery``  the inputs, their output names, hashes and point counts
- ``resume``     atomic writes and the per-input record that lets a rerun skip finished files
- ``task``       what a worker does with one file (wrap, checks, outputs), failures as rows
- ``blend``      ``--blend``: the same task by one headless Blender per file, .blend out
- ``runner``     the Dask cluster or scheduler, and the tasks on it (Dask is imported only there)
- ``report``     report.csv / report.json and the progress line
- ``cli``        the command line

NumPy/SciPy and, for running, ``dask[distributed]``; never bpy.
"""
