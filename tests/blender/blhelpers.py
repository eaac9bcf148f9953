"""Helpers shared by the Blender tests (a unique module name: conftest.py names can clash)."""

from __future__ import annotations

import threading
import time
from pathlib import Path
from types import SimpleNamespace

import bpy
import numpy as np
import pytest

from foil_addon.ops_wrap import WrapOperator

REPO = Path(__file__).resolve().parents[2]
SHARED_MODELS = REPO.parent / "shared" / "models"

#: small, fast parameters for wraps in tests
SMALL = dict(resolution=162, subdivisions=1, max_iterations=1500)


def mesh_object(name: str, points, faces=None):
    """A mesh object in the active scene with ``points`` as vertices (and optional faces)."""
    mesh = bpy.data.meshes.new(name)
    pts = np.asarray(points, dtype=np.float64)
    mesh.from_pydata(pts.tolist(), [], [] if faces is None else np.asarray(faces).tolist())
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    return obj


def paper_box(half_width: float = 1.0) -> np.ndarray:
    """The paper's box: 8 corners plus the 4 side-face centres (+-x, +-y) moved in to 85%."""
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    dents = np.array([[0.85, 0, 0], [-0.85, 0, 0], [0, 0.85, 0], [0, -0.85, 0]])
    return half_width * np.vstack([corners, dents])


def set_params(scene, **values) -> None:
    from foil_addon import props
    props.settings_from_values(scene.foil, values)


def edge_face_counts(mesh) -> np.ndarray:
    """How many faces use each undirected edge of ``mesh``."""
    from foil_addon import meshio
    faces = meshio.read_faces(mesh)
    edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    return counts


def fake_event(kind: str, value: str = "PRESS"):
    return SimpleNamespace(type=kind, value=value)


class StepGate:
    """Makes a modal wrap's worker thread take a step only when the test allows it, so what the
    test sees between ticks does not depend on how fast the machine steps. Installed over
    ``sim.step`` before the worker starts; ``open()`` lets it run freely."""

    def __init__(self, sim):
        self._step = sim.step
        self._permits = threading.Semaphore(0)
        self._open = False
        self.waiting = threading.Event()    # the worker waits here for a permit
        sim.step = self

    def __call__(self):
        if not self._open:
            self.waiting.set()
            self._permits.acquire()
            self.waiting.clear()
        return self._step()

    def allow(self, steps: int = 1) -> None:
        self._permits.release(steps)

    def open(self) -> None:
        self._open = True
        self._permits.release()


class FOIL_OT_wrap_modal_probe(WrapOperator, bpy.types.Operator):
    """The real operator (its mixin: see ops_wrap.WrapOperator), whose ``execute`` calls the real
    ``invoke`` (no window events under the bpy module) and keeps the running instance, so a test
    can call ``modal`` as Blender would. Its worker steps only as the test allows (``StepGate``)
    unless ``gated`` is False."""

    bl_idname = "foil.wrap_modal_probe"
    bl_label = "Wrap (modal test probe)"
    running = []
    gates = []
    gated = True

    def execute(self, context):
        FOIL_OT_wrap_modal_probe.running.append(self)
        return self.invoke(context, fake_event("NONE"))

    def _new_job(self, context):
        job = super()._new_job(context)
        if job is not None:
            job.gate = StepGate(job.sim)
            FOIL_OT_wrap_modal_probe.gates.append(job.gate)
            if not FOIL_OT_wrap_modal_probe.gated:
                job.gate.open()
        return job


#: small parameters for modal runs: a few hundred iterations at most
MODAL_SMALL = dict(resolution=42, subdivisions=1, max_iterations=400)


@pytest.fixture
def probe(empty_file):
    """``start(name="Box", points=paper_box(), **params)`` starts a modal wrap of a new mesh object
    and returns the running operator instance (its worker gated: see ``advance``)."""
    bpy.utils.register_class(FOIL_OT_wrap_modal_probe)
    FOIL_OT_wrap_modal_probe.running.clear()
    FOIL_OT_wrap_modal_probe.gates.clear()
    FOIL_OT_wrap_modal_probe.gated = True

    def start(name: str = "Box", points=None, **params):
        mesh_object(name, paper_box() if points is None else points)
        set_params(bpy.context.scene, **{**MODAL_SMALL, **params})
        assert bpy.ops.foil.wrap_modal_probe(source=name) == {"RUNNING_MODAL"}
        return FOIL_OT_wrap_modal_probe.running[-1]

    yield start
    bpy.ops.wm.read_homefile(use_empty=True)  # frees the leftover modal handlers (calls cancel())
    for gate in FOIL_OT_wrap_modal_probe.gates:   # let stopped workers leave their gate and end
        gate.open()
    FOIL_OT_wrap_modal_probe.running.clear()
    bpy.utils.unregister_class(FOIL_OT_wrap_modal_probe)


def advance(op, steps: int = 1, timeout: float = 60.0) -> set:
    """Let the gated worker take ``steps`` steps (fewer if the run ends), wait until it has
    published them, then send one TIMER event; returns what ``modal`` returned."""
    job = op._job
    target = job.sim.iteration + steps
    job.gate.allow(steps)
    deadline = time.monotonic() + timeout
    while not (job.stepper.ended.is_set()
               or (job.sim.iteration >= target and job.gate.waiting.is_set())):
        assert time.monotonic() < deadline, "the worker did not take its steps"
        time.sleep(0.001)
    return op.modal(bpy.context, fake_event("TIMER"))


def run_modal(op, max_ticks: int = 20000) -> set:
    """Open the worker's gate and send TIMER events (a short pause between them, as the event
    loop has) until the modal run ends; returns what ``modal`` returned last."""
    op._job.gate.open()
    for _ in range(max_ticks):
        ret = op.modal(bpy.context, fake_event("TIMER"))
        if ret != {"PASS_THROUGH"}:
            return ret
        time.sleep(0.002)
    raise AssertionError(f"the modal run did not end within {max_ticks} ticks")
