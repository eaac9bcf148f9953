"""The stepwise foil simulation that ``wrap``, the Blender operators and the tests all share.

One ``step()`` is the paper's computational workflow (Section 2.2.3) as named phases: forces
(springs and pressure), explicit Euler under the CFL bound, constraints (smoothing, contacts,
snapping), our guards (folds, crossings, enclosure), the commit with the epsilon test, and the
advance to the next level (midpoint subdivision) or a topology change. ``docs/architecture.md``
walks through it.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from . import budget
from .constraints import attraction, contact
from .geometry.intersect import has_self_intersection
from .geometry import float32, parallel
from .geometry.mesh import Topology, edge_lengths, subdivide_midpoint, vertex_normals
from .geometry.vectors import norms
from .guards.containment import Containment
from .guards.step_guard import guard_step
from .model import forces, integrate
from .model.cloud import Cloud, validate_points
from .model.levels import Level, plan_levels, resolve_params
from .model.sphere import initial_foil
from .params import FoilParams
from .recorder import Recorder
from .result import WrapResult
from .reporting import Reporting
from .state import FoilState
from .topology_changes import TopologyChanges

COARSE_LEVEL_BUDGET = 250  # a coarse level only prepares the next one: it need not settle fully
COARSE_EPSILON = 4.0       # a coarse level with at least as many cloud points as vertices ends
                           # at 4 times its epsilon: the next level's vertices refine its shape
MAX_RETREATS = 4           # gentler restarts of a level after a failed validation
VALIDATE_EVERY = 10        # iterations between exact self-intersection checks (and checkpoints)
DIVERGENCE_RADIUS = 10.0   # unit frame: the cloud spans 1, the initial sphere about 0.6
CONVERGENCE_WINDOW = 20    # the epsilon test also accepts a mean step over this many iterations
                           # below epsilon: contacts chatter in place, they no longer travel
LANDING_WINDOW = 8         # a landed floating level's drift test looks back this many iterations,
LANDING_EPSILON = 2.0      # at this many times the floating level's epsilon: it rests on the
                           # shape it floated to, and the next level refines it (docs/design.md)
LANDED_SNAPS = 1e-3        # snaps a step, per vertex, that still let a landed level meet its test
SETTLE_AFTER = 40          # iterations into the finest level after which the step cap decays,
SETTLE_AFTER_LANDING = 15  # the same after a floating level (contact.floats), which landed on the
                           # cloud: the finest level starts within about half an edge of it
SETTLE_DECAY = 0.35        # by this factor per iteration: contacts that chatter come to rest,
                           # and the foil settles closer to the points than it does at full step
                           # (docs/design.md, "Coming to rest", has the figures)
SETTLED_CAP = 0.5          # the settle ends the finest level at its first step capped below this
                           # share of epsilon: no move the cap bounds can then meet the test, and
                           # what still moves (a snap at a time, the guard taking it back, the
                           # smoothing far from every point) does not hold the level
SETTLE_SMOOTHING_REACH = 1.0  # edges: foil this close to a cloud point smooths with the cap too
FAR_MOVES = 4.0            # in the settle, a move farther than SETTLE_SMOOTHING_REACH from every
                           # point counts this many times less in the epsilon test: nothing holds
                           # the foil there, the smoothing only evens it (docs/design.md)
STEP_CAP = 0.25            # mean edges: the most a vertex moves in one step (no jump past a contact)
MEND_REACH, MEND_CAP = 2.0, 0.25  # mean edges: the finest level's point-face contact
ENCLOSURE_ALLOWANCE = 1e-4  # unit frame: a point this little outside the foil counts as on it

UNSETTLED = ("the foil could not settle without passing through itself; the last valid state is "
             "kept. Lower pressure or raise stiffness, or increase resolution.")
KEPT_CROSSING = ("the foil kept trying to pass through itself; the last valid state is kept. "
                 "Lower pressure or raise stiffness, or increase resolution.")
DIVERGED = ("the dynamics diverged (the foil flew apart); lower time_step or pressure, or raise "
            "damping. The last valid state is kept.")


@dataclass(frozen=True)
class StepInfo:
    iteration: int
    level: int
    max_displacement: float   # cloud units
    fixed_count: int
    n_vertices: int
    topology_changed: bool
    done: bool


class _Step(NamedTuple):
    """What the phases of one step share: the state before it and the step's scales."""
    x_old: np.ndarray
    lengths: np.ndarray      # of the edges, before the step
    free: np.ndarray
    mean_edge: float
    cap: float               # the largest move of a vertex in this step
    settling: float          # 1, or the settle's decaying factor


class FoilSimulation(TopologyChanges, Reporting):
    """A foil contracting around ``points``; advance it with ``step()`` or iterate ``steps()``."""

    def __init__(self, points, params: FoilParams | None = None, *, shape_keys: bool = False):
        """``shape_keys``: the frames will also become shape keys (counted in the memory budget)."""
        raw = validate_points(points)
        self.params = params if params is not None else FoilParams()
        # Refuse up front what would not fit, or record fewer frames if that is enough.
        self.memory = budget.check_memory(len(raw), self.params, shape_keys=shape_keys)
        self.cloud = Cloud.from_points(raw)
        self.resolved = resolve_params(self.params, self.cloud)   # every knob with a value
        self.plan = plan_levels(self.params, self.cloud)
        radius = (1.0 + self.params.margin) * float(norms(self.cloud.points).max())
        x, faces = initial_foil(self.plan.resolution, np.zeros(3), radius)
        self.state = FoilState.at_rest(x, len(self.cloud.points))
        self.recorder = Recorder(self.params.record_every, self.memory.max_frames)
        self.containment = Containment(self.cloud.points, ENCLOSURE_ALLOWANCE)
        self.level_index = 0
        self.level_start = 0        # the iteration the current level started at
        self.splits = 0             # edges split between subdivisions (``refine``)
        self.collapses = 0          # fin edges collapsed (``collapse``)
        self.flips = 0              # diagonals traded at the end (``flips``)
        self.done = False
        self.converged = False
        self.message = ""
        self._last_displacement = np.inf
        self._window: list[np.ndarray] = []   # the last positions, for the drift test
        self._stalled = False
        self._retreats = 0
        self._checkpoint: FoilState | None = None
        self._float32: tuple[int, float32.Float32Check] | None = None   # (iteration, verdict)
        self._floating_level = False
        self._decay = None          # what the last ``_edge_stiffness`` computed, and for what
        self._enter_level(faces)
        self._validate()
        self._record(force=True)

    # -- public state, in cloud units -----------------------------------------------------------
    @property
    def x(self) -> np.ndarray:
        """Positions in the unit frame (``positions`` in cloud units)."""
        return self.state.x

    @property
    def v(self) -> np.ndarray:
        return self.state.v

    @property
    def fixed(self) -> np.ndarray:
        return self.state.fixed

    @property
    def iteration(self) -> int:
        return self.state.iteration

    @iteration.setter
    def iteration(self, value: int) -> None:
        self.state.iteration = value

    @property
    def stage(self) -> int:
        return self.state.stage

    @property
    def positions(self) -> np.ndarray:
        return self.cloud.to_cloud(self.state.x)

    @property
    def faces(self) -> np.ndarray:
        return self.level.topo.faces

    # -- stepping -------------------------------------------------------------------------------
    def steps(self):
        """Generator of StepInfo until the run is done."""
        while not self.done:
            yield self.step()

    def step(self) -> StepInfo:
        if self.done:
            return self._info(0.0, False)
        s = self._begin()
        x = s.x_old + integrate.clip_rows(self.level.dt * self._integrate(s), s.cap)
        if not np.isfinite(x).all() or np.abs(x).max() > DIVERGENCE_RADIUS:
            return self._stop_diverged()
        normals, push = self._constrain(x, s)
        fixed_before, taken_before = self.state.fixed.copy(), self.state.taken.copy()
        snapped = self._snap(x)
        reverted, unsnapped = self._guard(s.x_old, x, fixed_before, taken_before, s.mean_edge)
        snapped -= unsnapped
        if snapped:
            self.level.stiffness_matrix = None
        displacement, drift = self._commit(x, s, normals, push > 0, reverted)
        changed = self._advance(displacement, drift, snapped, s)
        if self.done and self.params.edge_flips:
            self._flip_edges()
        # A new level starts a frame; a split does not move the surface, so it needs none.
        self._record(force=self.done or (changed and self.level_start == self.iteration))
        return self._info(displacement * self.cloud.scale, changed)

    def _begin(self) -> _Step:
        lengths = edge_lengths(self.state.x, self.level.topo.edges)
        mean_edge = float(lengths.mean())
        settling = self._settling()
        return _Step(self.state.x.copy(), lengths, ~self.state.fixed, mean_edge,
                     STEP_CAP * mean_edge * settling, settling)

    def _integrate(self, s: _Step) -> np.ndarray:
        """The paper's forces (Hooke springs k (|d| - L) / L with the Appendix A decay, pressure
        p n_f A_f / 3) and the new velocities: explicit Euler, or the semi-implicit option."""
        lvl, p, x = self.level, self.resolved, self.state.x
        rest = forces.rest_lengths(s.lengths, p.rest_length_ratio, p.tension_only)
        k_edge = self._edge_stiffness(rest)
        pressure = forces.pressure_forces(x, lvl.topo, lvl.pressure)
        if p.attraction > 0:
            pressure *= attraction.pressure_factor(
                x, vertex_normals(x, lvl.topo), s.free, lvl.neighbours,
                lvl.obstacles.points, s.mean_edge, p.attraction)[:, None]
        force = forces.spring_forces(x, lvl.topo, rest, k_edge, p.tension_only) + pressure
        if p.integrator == "euler":
            return integrate.explicit_euler(self.state.v, force, s.free, p.mass, lvl.damping, lvl.dt)
        if lvl.stiffness_matrix is None:
            lvl.stiffness_matrix = integrate.spring_laplacian(lvl.topo.edge_incidence, k_edge / rest)
        return integrate.semi_implicit(self.state.v, force, s.free, p.mass, lvl.damping, lvl.dt,
                                       lvl.stiffness_matrix)

    def _constrain(self, x: np.ndarray, s: _Step) -> tuple[np.ndarray, np.ndarray]:
        """Smoothing (the paper's), self-collision and the contacts with the cloud, in place.
        Returns the vertex normals and each vertex's push off the cloud along its normal."""
        lvl, p = self.level, self.resolved
        normals = vertex_normals(x, lvl.topo)
        if p.smoothing > 0 and self.iteration % p.smoothing_interval == 0:
            x += (self._smoothing_weight(x, s.settling, s.mean_edge)
                  * contact.tangential_smoothing(x, normals, s.free, lvl.topo, p.smoothing,
                                                 p.smoothing_passes))
        if p.self_collision:
            x += integrate.clip_rows(contact.self_collision(x, normals, s.free, lvl.topo,
                                                            lvl.self_gap(s.mean_edge)), s.cap)
        obst = lvl.obstacles
        reach = p.support_scale or p.support_edge_factor * s.mean_edge
        thickness = p.contact_thickness
        if self._floats():
            thickness = max(thickness, contact.COARSE_THICKNESS * s.mean_edge)
        push = contact.support_contact(x, normals, s.free, lvl.neighbours, obst.points, reach,
                                       thickness)
        x += np.minimum(push, s.cap)[:, None] * normals
        if self.level_index == self.plan.subdivisions:
            # The finest level also mends points that poke out between vertices (gentler after
            # each retreat, like pressure).
            mend = contact.point_face_contact(x, s.free, lvl.topo, lvl.around, self.cloud.points,
                                              p.contact_thickness, MEND_REACH * s.mean_edge,
                                              MEND_CAP * s.mean_edge, self.containment.nearest)
            x += integrate.clip_rows(mend * 0.5 ** self._retreats, s.cap)
        return normals, push

    def _floats(self) -> bool:
        return self._floating_level and not self._landed

    def _snap(self, x: np.ndarray) -> int:
        """The paper's snapping: free vertices within the tolerance of a cloud point take it."""
        st, obst = self.state, self.level.obstacles
        return contact.snap(x, st.fixed, st.snapped_point, st.taken, obst.real_tree, obst.real,
                            obst.real_ids, self.resolved.snapping_tolerance, self.level.topo)

    def _guard(self, x_old, x, fixed_before, taken_before, mean_edge) -> tuple[np.ndarray, int]:
        """The fold, crossing and enclosure guards on the step ``x_old -> x`` (in place), and the
        snaps they took back. Returns the vertices put back and how many snaps were undone."""
        reverted = guard_step(self.level, self.containment, x_old, x, taken_before, mean_edge,
                              self.state.crowded)
        undone = reverted & self.state.fixed & ~fixed_before
        if undone.any():      # a snap that would let other points out is taken back
            self.state.let_go(undone)
        return reverted, int(undone.sum())

    def _commit(self, x, s: _Step, normals, touched, reverted) -> tuple[float, float]:
        """The step's velocities and positions; returns the largest displacement (in the settle,
        far moves count FAR_MOVES times less) and the drift (the mean step over the convergence
        window) for the epsilon test."""
        st = self.state
        st.v = (x - s.x_old) / self.level.dt
        # Contacts are inelastic: a vertex pushed out keeps no normal velocity, else it bounces off
        # the cloud and comes back, a limit cycle that never meets the epsilon test.
        vn = np.einsum("ij,ij->i", st.v[touched], normals[touched])
        st.v[touched] -= vn[:, None] * normals[touched]
        st.v[st.fixed | reverted] = 0.0
        moves = norms(x - s.x_old)
        if s.settling < 1.0:     # test: test_wrap.py::test_the_settle_counts_far_moves_at_a_quarter
            moves[self._far_from_points(x, s.mean_edge)] /= FAR_MOVES
        displacement = float(moves.max())
        st.x = x
        window = LANDING_WINDOW if self._landed else CONVERGENCE_WINDOW   # landing empties it
        self._window.append(x.copy())
        if len(self._window) > window + 1:
            self._window.pop(0)
        drift = (float(norms(x - self._window[0]).max()) / (len(self._window) - 1)
                 if len(self._window) > window else np.inf)
        st.iteration += 1
        self._last_displacement = displacement
        return displacement, drift

    def _advance(self, displacement: float, drift: float, snapped: int, s: _Step) -> bool:
        """Validation, the epsilon test of the level (coarser levels: a looser epsilon and an
        iteration budget; the finest level also ends once its settle caps a step below
        SETTLED_CAP epsilon), the next level or the end, or a topology change at a checkpoint.
        Whether the topology changed."""
        if self.iteration % VALIDATE_EVERY == 0 and not self._validate():
            self._retreat()
        level_epsilon = self.resolved.epsilon * 2.0 ** (self.plan.subdivisions - self.level_index)
        coarse = self.level_index < self.plan.subdivisions
        floating = self._floats()
        if self._dense_level:        # it prepares the next level, from the air if it floats
            level_epsilon *= COARSE_EPSILON * (LANDING_EPSILON if self._landed else 1.0)
        # A landed level's last vertices come onto the points one by one: a trickle of snaps
        # (3-9 a step of the 200k bunny's 31,000 vertices, for 30 iterations after its drift
        # met the test) does not hold it; the next level snaps anew.
        snaps_allowed = LANDED_SNAPS * len(self.state.x) if self._landed else 0
        settled_down = s.settling < 1.0 and s.cap < SETTLED_CAP * level_epsilon
        settled = ((min(displacement, drift) < level_epsilon and snapped <= snaps_allowed
                    or settled_down) and not self.containment.undone)
        if settled and floating:   # it lands: on at contact_thickness until it meets the test again
            self._landed, self._window, settled = True, [], False
            self.containment.use_cover(False)    # the foil comes down onto every point
        ends = self._stalled or settled or (coarse and self.iteration - self.level_start
                                            >= COARSE_LEVEL_BUDGET)
        if ends and not self._stalled and not self._validate():
            if settled and not coarse and self._retreats < MAX_RETREATS:
                # It settled through itself: on from the last valid state, more gently, as
                # after any failed validation (ending here would leave the run unconverged).
                self._retreat()
                self._window = []      # the drift test must not count the states undone
                ends = False
            else:
                self._rollback()
                self._stalled = True
                self.message = self.message or UNSETTLED
        if ends:
            return self._level_converged()
        if self.iteration >= self.params.max_iterations:
            if not self._validate():
                self._rollback()
            self.done = True
            self.message = (f"stopped at max_iterations={self.params.max_iterations} before the "
                            f"epsilon test was met; raise max_iterations or epsilon.")
            return False
        if self._checkpoint.iteration == self.iteration and self._settling() == 1.0:
            return self._remesh(s.mean_edge)   # a state just validated, not settling
        return False

    def _info(self, displacement: float, topology_changed: bool) -> StepInfo:
        return StepInfo(self.iteration, self.level_index, displacement, int(self.state.fixed.sum()),
                        len(self.state.x), topology_changed, self.done)

    # -- validity, checkpoints and retreats ------------------------------------------------------
    def _validate(self) -> bool:
        """Exact self-intersection test; a valid state becomes the checkpoint to fall back to."""
        if has_self_intersection(self.state.x, self.level.topo.faces):
            return False
        self._checkpoint_now()
        return True

    def _checkpoint_now(self) -> None:
        self._checkpoint = self.state.copy()

    def _rollback(self) -> None:
        self.state = self.state.rolled_back(self._checkpoint)
        self.containment.survey(self.state.x)
        self.recorder.truncate(self._checkpoint.iteration)

    def _retreat(self) -> None:
        """Back to the last valid state, and on more gently: half the pressure, half the step.
        After MAX_RETREATS of them the level ends where it is (still valid)."""
        self._rollback()
        self.level.pressure *= 0.5
        self.level.dt *= 0.5
        self._retreats += 1
        if self._retreats > MAX_RETREATS:
            self.message = KEPT_CROSSING
            self._stalled = True

    def _stop_diverged(self) -> StepInfo:
        self._rollback()
        self.done = True
        self.message = DIVERGED
        self._record(force=True)
        return self._info(float("nan"), False)

    # -- the settle ------------------------------------------------------------------------------
    def _smoothing_weight(self, x, settling, mean_edge):
        """How much of the smoothing each vertex takes. In the settle, ``settling`` within an edge
        of a cloud point, where against the guards' put-backs and the snaps it would keep the foil
        chattering for dozens of steps; all of it on foil farther from every point (the membrane
        between a sparse cloud's pins), where it only evens the triangles."""
        if settling >= 1.0:
            return settling
        return np.where(self._far_from_points(x, mean_edge), 1.0, settling)[:, None]

    def _far_from_points(self, x, mean_edge) -> np.ndarray:
        """(n,) vertices farther than SETTLE_SMOOTHING_REACH edges from every cloud point."""
        gap, _ = self.level.obstacles.real_tree.query(
            x, distance_upper_bound=SETTLE_SMOOTHING_REACH * mean_edge,
            workers=parallel.workers(len(x)))
        return ~np.isfinite(gap)

    def _settling(self) -> float:
        """1, or a factor that decays once the finest level has run SETTLE_AFTER iterations
        (SETTLE_AFTER_LANDING after a floating level: tests/core/test_coarse_contact.py)."""
        late = self.iteration - self.level_start - self._settle_after
        if self.level_index < self.plan.subdivisions or late <= 0:
            return 1.0
        return SETTLE_DECAY ** late

    # -- levels ---------------------------------------------------------------------------------
    def _enter_level(self, faces: np.ndarray) -> None:
        topo = Topology.from_faces(faces, len(self.state.x))
        # The level before floated (still set from it): this one starts on the shape it landed on.
        self._settle_after = SETTLE_AFTER_LANDING if self._floating_level else SETTLE_AFTER
        # Whether this level floats until it lands (contact.floats): a property of its plan.
        self._floating_level = contact.level_floats(len(self.cloud.points), self.plan,
                                                    self.level_index)
        self._landed = False        # a floating level that met its test rests from then on
        self._dense_level = contact.level_is_dense(len(self.cloud.points), self.plan,
                                                   self.level_index)
        self.level = Level.build(topo, self.state.x, self.cloud, self.resolved, self.plan,
                                 self.level_index)
        self.containment.enter_level(topo, self.level.around, self.state.x)
        self.containment.use_cover(self._floating_level)   # floating high: guards/cover.py
        problem = self.level.time_step_problem(self.resolved)
        if problem:     # the state so far is valid: keep it rather than run into a blow-up
            self.done = True
            self.message = problem

    def _level_converged(self) -> bool:
        """The level met its test: the run ends (finest level), or the foil is subdivided."""
        stalled, self._stalled = self._stalled, False
        if self.level_index >= self.plan.subdivisions:
            self.done = True
            if not stalled:
                self.converged = True
                self.message = f"converged after {self.iteration} iterations."
            return False
        self._record(force=True)
        faces, prolong = subdivide_midpoint(self.level.topo.faces, len(self.state.x))
        self._refine_state(prolong)
        self.state.v = np.zeros_like(self.state.x)
        self.level_index += 1
        self._enter_level(faces)
        self._checkpoint_now()   # subdividing a valid foil keeps it valid: no test needed
        self._retreats = 0
        self.level_start = self.iteration
        self._window = []
        return True

    def _edge_stiffness(self, rest: np.ndarray) -> np.ndarray:
        """k_ij = k L_ij (so tension does not depend on resolution) times the Appendix A decay.
        The decay is kept for the state it was computed on: a recorded frame's energy and the
        next step's forces read the same positions (a k-d tree over the fixed vertices each).
        Test: test_wrap.py::test_the_kept_stiffness_decay_follows_the_snaps."""
        p, st, lvl = self.resolved, self.state, self.level
        cached = self._decay       # weak references: a state moved on is not kept alive for it
        if (cached is None or cached[0]() is not st.x or cached[1]() is not lvl.topo
                or cached[2] != lvl.foil_spacing or not np.array_equal(cached[3], st.fixed)):
            decay = forces.stiffness_decay(st.x, lvl.topo, st.fixed, lvl.foil_spacing,
                                           p.distance_factor_strength,
                                           self.radius_of_effectiveness)
            cached = self._decay = (weakref.ref(st.x), weakref.ref(lvl.topo), lvl.foil_spacing,
                                    st.fixed.copy(), decay)
        return p.stiffness * rest * cached[4]

    @property
    def radius_of_effectiveness(self) -> float:
        """Appendix A radius, in the unit frame."""
        return forces.radius_of_effectiveness(self.level.foil_spacing,
                                              self.resolved.distance_factor_strength,
                                              self.resolved.snapping_tolerance)


def wrap(points, params: FoilParams | None = None, callback=None) -> WrapResult:
    """Wrap ``points`` ((N, 3) array-like) in a closed foil; ``callback(StepInfo)`` sees every step."""
    sim = FoilSimulation(points, params)
    for info in sim.steps():
        if callback is not None:
            callback(info)
    return sim.result()
