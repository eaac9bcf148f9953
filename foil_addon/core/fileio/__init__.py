"""Reading point clouds and writing meshes (PLY, OBJ, XYZ/CSV/TXT, NPY).
"""
