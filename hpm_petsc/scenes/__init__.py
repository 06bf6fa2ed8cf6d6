"""Scenes: one experiment each (schema section, initial state, forcings, diagnostics), one
file each.  A module here that defines `SCENE` (a Scene subclass) is a scene; its `name` is
the `problem:` of its case files.  The engine (run.py) looks scenes up here and knows none
by name: adding a scene is adding a file (docs/scenes.md)."""
import importlib
import pkgutil

_SCENES = None


def all_scenes():
    """name → Scene class, for every module of this package that defines SCENE."""
    global _SCENES
    if _SCENES is None:
        found = {}
        for info in pkgutil.iter_modules(__path__):
            if info.name.startswith("_") or info.name == "base":
                continue
            scene = getattr(importlib.import_module(f"{__name__}.{info.name}"), "SCENE", None)
            if scene is not None:
                found[scene.name] = scene
        _SCENES = found
    return _SCENES


def scene_for(case):
    return all_scenes()[case.problem]
