"""Foil for Blender: wrap a point cloud in a closed watertight mesh by a contracting flexible foil.

The simulation is ``core`` (NumPy/SciPy, no bpy); everything else here is the Blender side:

- ``paramspec``  how the UI and the command line word each ``FoilParams`` field's metadata (no bpy)
- ``props``      the ``Scene.foil`` settings generated from ``FoilParams``
- ``source``     points from objects' evaluated geometry (Edit Mode, instances), in world space
- ``detail``     Detail Size (scene units) to the core's target vertex count
- ``attributes`` colours and point attributes carried to the foil from the nearest point
- ``meshio``     meshes, shape keys, F-curves, vertex groups and attributes from NumPy, in bulk
- ``api``        ``create_foil_object``, ``points_from_object``, ``wrap_object`` for scripts
- ``job``        one running wrap (simulation, live preview, progress)
- ``ops_wrap``   the ``foil.wrap`` operator (modal in the UI, to the end in scripts / background)
- ``finalize``, ``ops_finalize``  the final surface for exporters (``foil.apply_final_shape``)
- ``ops_presets``, ``presets``  shipped parameter sets (presets.json) and the user's own
- ``panel``      the "Foil" sidebar tab
- ``menus``      "Wrap in Foil" in the Object and right-click menus
- ``prefs``      add-on preferences: memory ceiling, threads
- ``cli``        ``blender -b --command foil ...``
- ``handlers``   stop running wraps when a file is loaded

Importing this package does not import bpy (so ``foil_addon.core`` works in any Python);
``register()`` loads the Blender modules.
"""

from __future__ import annotations


def classes() -> tuple:
    """Every Blender class, in registration order (unregistered in reverse)."""
    from . import ops_finalize, ops_presets, ops_wrap, panel, prefs, props
    return (*prefs.classes, *props.classes, *ops_wrap.classes, *ops_finalize.classes,
            *ops_presets.classes, *panel.classes)


def register() -> None:
    import bpy

    from . import cli, handlers, menus, ops_presets, prefs, props
    for cls in classes():
        bpy.utils.register_class(cls)
    prefs.apply()
    ops_presets.register_preset_path()
    props.register_properties()
    handlers.register()
    cli.register()
    menus.register()


def unregister() -> None:
    import bpy

    from . import cli, handlers, job, menus, ops_presets, prefs, props
    job.stop_all("the Foil add-on was disabled")
    prefs.restore()
    ops_presets.unregister_preset_path()
    menus.unregister()
    cli.unregister()
    handlers.unregister()
    props.unregister_properties()
    for cls in reversed(classes()):
        bpy.utils.unregister_class(cls)
