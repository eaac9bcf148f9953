"""Foil extension entry point: the add-on itself is the ``foil_addon`` package beside this file.

It is imported only inside register/unregister, so that this file imports on its own too (pytest
collects the repository root as a package, under whatever name the checkout's folder has).
"""


def register() -> None:
    from . import foil_addon
    foil_addon.register()


def unregister() -> None:
    from . import foil_addon
    foil_addon.unregister()
