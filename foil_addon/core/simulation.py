"""The stepwise foil simulation that ``wrap``, the Blender operators and the tests all share.

One ``step()`` is the paper's computational workflow (Section 2.2.3): forces, integration,
convergence test, smoothing and snapping, plus our contact constraints. Levels run coarse to fine:
when a level meets the epsilon test the foil is midpoint-subdivided and contraction goes on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .constraints import attraction, contact
from . import budget
from .remesh import collapse, flips, refine
from .model import forces, integrate
from .geometry import parallel
from .model.cloud import Cloud, validate_points
from .guards.containment import Containment
from .guards.crossings import CLOSE_EDGES, close_face_pairs, crossing_guard
from .guards.folds import fold_guard
from .model.levels import SPLIT_GROWTH, Level, plan_levels, planned_vertices, resolve_params
from .geometry.intersect import has_self_intersection
from .geometry.mesh import (Topology, edge_lengths, enclosed_volume, face_normals_areas, row_columns,
                   subdivide_midpoint, vertex_normals)
from .geometry.quality import triangle_min_angles
from .params import FoilParams
from .result import STAT_KEYS, WrapResult
from .model.sphere import initial_foil
from .geometry.vectors import norms


COARSE_LEVEL_BUDGET = 250  # a coarse level only prepares the next one: it need not settle fully
MAX_RETREATS = 4           # gentler restarts of a level after a failed validation
VALIDATE_EVERY = 10        # iterations between exact self-intersection checks (and checkpoints)
DIVERGENCE_RADIUS = 10.0   # unit frame: the cloud spans 1, the initial sphere about 0.6
CONVERGENCE_WINDOW = 20    # the epsilon test also accepts a mean step over this many iterations
                           # below epsilon: contacts chatter in place, they no longer travel
SETTLE_AFTER = 60          # iterations into the finest level after which the step cap decays,
SETTLE_DECAY = 0.8         # by this factor per iteration: contacts that chatter come to rest,
                           # and the foil settles closer to the points than it does at full step
SETTLE_SMOOTHING_REACH = 1.0  # edges: foil this close to a cloud point smooths with the cap too
COLLAPSE_PASSES = 2        # rounds of fin collapses at one checkpoint (each is an independent set)
COLLAPSE_LEVELS = 2        # the finest level and the one before collapse fins (where they form)
COARSE_COLLAPSE_UNTIL = 40  # iterations into a coarser level after which it collapses no more:
                           # later collapses kept the 20k bunny's second level from settling
GUARD_PASSES = 3           # alternations of the fold and enclosure guards per step
ENCLOSURE_ALLOWANCE = 1e-4  # unit frame: a point this little outside the foil counts as on it


@dataclass(frozen=True)
class StepInfo:
    iteration: int
    level: int
    max_displacement: float   # cloud units
    fixed_count: int
    n_vertices: int
    topology_changed: bool
    done: bool


class FoilSimulation:
    """A foil contracting around ``points``; advance it with ``step()`` or iterate ``steps()``."""

    def __init__(self, points, params: FoilParams | None = None, *, shape_keys: bool = False):
        """``shape_keys``: the frames will also become shape keys (counted in the memory budget)."""
        raw = validate_points(points)
        self.params = params if params is not None else FoilParams()
        # Refuse up front what would not fit, or record fewer frames if that is enough.
        self.memory = budget.check_memory(len(raw), self.params, shape_keys=shape_keys)
        self.cloud = Cloud.from_points(raw)
        self.resolved = resolve_params(self.params, self.cloud)
        self.plan = plan_levels(self.params, self.cloud)
        centre = np.zeros(3)
        radius = (1.0 + self.params.margin) * float(norms(self.cloud.points).max())
        x, faces = initial_foil(self.plan.resolution, centre, radius)
        self.x = x
        self.v = np.zeros_like(x)
        self.fixed = np.zeros(len(x), dtype=bool)
        self.snapped_point = np.full(len(x), -1, dtype=np.int64)
        self.taken = np.zeros(len(self.cloud.points), dtype=bool)
        self.iteration = 0
        self.level_index = 0
        self.stage = 0              # topology changes so far (subdivisions, splits, collapses)
        self.splits = 0             # edges split between subdivisions (``refine``)
        self.collapses = 0          # fin edges collapsed (``collapse``)
        self._faithful_from = 0     # first stage whose frames the current topology traces exactly
                                    # (no collapse since: only subdivisions and splits)
        self.done = False
        self.converged = False
        self.message = ""
        self._prolongations: list[sp.csr_matrix] = []
        self._frames: list[tuple[int, np.ndarray]] = []
        self._stats: dict[str, list] = {key: [] for key in STAT_KEYS}
        self._stride = self.params.record_every
        self._last_displacement = np.inf
        self._level_start = 0
        self._window: list[np.ndarray] = []
        self._stalled = False
        self._retreats = 0
        self._checkpoint = None
        self.flips = 0              # diagonals traded at the end (``flips``)
        self._crowded = np.zeros(len(x), dtype=bool)  # near another sheet of foil at some step
        self.containment = Containment(self.cloud.points, ENCLOSURE_ALLOWANCE)
        self._enter_level(faces)
        self._validate()
        self._record(force=True)

    # -- public state, in cloud units -----------------------------------------------------------
    @property
    def positions(self) -> np.ndarray:
        return self.cloud.to_cloud(self.x)

    @property
    def faces(self) -> np.ndarray:
        return self.level.topo.faces

    @property
    def estimated_total_iterations(self) -> int:
        return self.params.max_iterations

    # -- stepping -------------------------------------------------------------------------------
    def steps(self):
        """Generator of StepInfo until the run is done."""
        while not self.done:
            yield self.step()

    def step(self) -> StepInfo:
        if self.done:
            return self._info(0.0, False)
        lvl, p = self.level, self.resolved
        free = ~self.fixed
        x_old = self.x.copy()

        lengths = edge_lengths(self.x, lvl.topo.edges)
        mean_edge = float(lengths.mean())
        rest = forces.rest_lengths(lengths, p.rest_length_ratio, p.tension_only)
        k_edge = self._edge_stiffness(rest)
        pressure = forces.pressure_forces(self.x, lvl.topo, lvl.pressure)
        if p.attraction > 0:
            pressure *= attraction.pressure_factor(
                self.x, vertex_normals(self.x, lvl.topo), free, lvl.obstacles.tree,
                lvl.obstacles.points, mean_edge, p.attraction)[:, None]
        force = forces.spring_forces(self.x, lvl.topo, rest, k_edge, p.tension_only) + pressure
        if p.integrator == "euler":
            v = integrate.explicit_euler(self.v, force, free, p.mass, lvl.damping, lvl.dt)
        else:
            if lvl.stiffness_matrix is None:
                lvl.stiffness_matrix = integrate.spring_laplacian(lvl.topo.edge_incidence, k_edge / rest)
            v = integrate.semi_implicit(self.v, force, free, p.mass, lvl.damping, lvl.dt,
                                        lvl.stiffness_matrix)
        settling = self._settling()
        cap = 0.25 * mean_edge * settling
        x = self.x + _clip_rows(lvl.dt * v, cap)

        if not np.isfinite(x).all() or np.abs(x).max() > DIVERGENCE_RADIUS:
            return self._stop_diverged()

        normals = vertex_normals(x, lvl.topo)
        if p.smoothing > 0 and self.iteration % p.smoothing_interval == 0:
            x += (self._smoothing_weight(x, settling, mean_edge)
                  * contact.tangential_smoothing(x, normals, free, lvl.topo, p.smoothing,
                                                 p.smoothing_passes))
        if p.self_collision:
            x += _clip_rows(contact.self_collision(x, normals, free, lvl.topo,
                                                   lvl.self_gap(mean_edge)), cap)
        obst = lvl.obstacles
        reach = p.support_scale or p.support_edge_factor * mean_edge
        push = contact.support_contact(x, normals, free, obst.tree, obst.points, reach,
                                       p.contact_thickness)
        x += np.minimum(push, cap)[:, None] * normals
        if self.level_index == self.plan.subdivisions:
            # The finest level also mends points that poke out between vertices (gentler after
            # each retreat, like pressure).
            mend = contact.point_face_contact(x, free, lvl.topo, lvl.around, self.cloud.points,
                                              p.contact_thickness, 2.0 * mean_edge, 0.25 * mean_edge,
                                              self.containment.nearest)
            x += _clip_rows(mend * 0.5 ** self._retreats, cap)
        fixed_before, taken_before = self.fixed.copy(), self.taken.copy()
        snapped = contact.snap(x, self.fixed, self.snapped_point, self.taken, obst.real_tree,
                               obst.real, obst.real_ids, p.snapping_tolerance, lvl.topo)
        reverted, unsnapped = self._guard(x_old, x, fixed_before, taken_before, mean_edge)
        snapped -= unsnapped
        if snapped:
            lvl.stiffness_matrix = None

        self.v = (x - x_old) / lvl.dt
        # Contacts are inelastic: a vertex pushed out keeps no normal velocity, else it bounces off
        # the cloud and comes back, a limit cycle that never meets the epsilon test.
        touched = push > 0
        vn = np.einsum("ij,ij->i", self.v[touched], normals[touched])
        self.v[touched] -= vn[:, None] * normals[touched]
        self.v[self.fixed | reverted] = 0.0
        displacement = float(norms(x - x_old).max())
        self.x = x
        self._window.append(x.copy())
        if len(self._window) > CONVERGENCE_WINDOW + 1:
            self._window.pop(0)
        drift = (float(norms(x - self._window[0]).max()) / (len(self._window) - 1)
                 if len(self._window) > CONVERGENCE_WINDOW else np.inf)
        self.iteration += 1
        self._last_displacement = displacement

        topology_changed = False
        if self.iteration % VALIDATE_EVERY == 0 and not self._validate():
            self._retreat()
        level_epsilon = p.epsilon * 2.0 ** (self.plan.subdivisions - self.level_index)
        coarse = self.level_index < self.plan.subdivisions
        settled = (min(displacement, drift) < level_epsilon and snapped == 0
                   and not self.containment.undone)
        ends = self._stalled or settled or (coarse and self.iteration - self._level_start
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
                self.message = self.message or (
                    "the foil could not settle without passing through itself; the last valid "
                    "state is kept. Lower pressure or raise stiffness, or increase resolution.")
        if ends:
            topology_changed = self._level_converged()
        elif self.iteration >= self.params.max_iterations:
            if not self._validate():
                self._rollback()
            self.done = True
            self.message = (f"stopped at max_iterations={self.params.max_iterations} before the "
                            f"epsilon test was met; raise max_iterations or epsilon.")
        elif self._checkpoint[0] == self.iteration and self._settling() == 1.0:
            topology_changed = self._remesh(mean_edge)   # a state just validated, not settling
        if self.done and self.params.edge_flips:
            self._flip_edges()
        # A new level starts a frame; a split does not move the surface, so it needs none.
        self._record(force=self.done or (topology_changed and self._level_start == self.iteration))
        return self._info(displacement * self.cloud.scale, topology_changed)

    def _guard(self, x_old, x, fixed_before, taken_before, mean_edge) -> tuple[np.ndarray, int]:
        """The fold, crossing and enclosure guards on the step ``x_old -> x`` (in place), and the
        snaps they took back undone. Returns the vertices put back and how many snaps were undone.

        Putting vertices back for one guard may upset another, so they alternate, and the
        enclosure guard always has the last word.
        """
        topo, edge_faces = self.level.topo, self.level.edge_faces
        around, radius = self.level.around, CLOSE_EDGES * mean_edge
        close = close_face_pairs(x, topo, around, radius, x_old)   # once per step
        self._mark_crowded(x, close)

        def sheet_guards(moved):
            """``moved``: the vertices put back since the last crossing test (None: all), the only
            ones whose faces can have come to cross."""
            folded = fold_guard(x_old, x, topo.faces, edge_faces)
            crossed = crossing_guard(x_old, x, topo, around, radius, close,
                                     None if moved is None else moved | folded)
            return folded | crossed

        reverted = sheet_guards(None)
        changed = None
        for _ in range(GUARD_PASSES):
            contained = self.containment.guard(x_old, x, taken_before, changed)
            reverted |= contained
            if not contained.any():
                break
            changed = sheet_guards(contained)
            if not changed.any():
                break
            reverted |= changed
        else:
            reverted |= self.containment.guard(x_old, x, taken_before, changed)
        undone = reverted & self.fixed & ~fixed_before
        if undone.any():      # a snap that would let other points out is taken back
            self.taken[self.snapped_point[undone]] = False
            self.snapped_point[undone] = -1
            self.fixed[undone] = False
        return reverted, int(undone.sum())

    def _mark_crowded(self, x, close) -> None:
        """Record the corners of close faces whose normals are more than 120 degrees apart: two
        sheets of foil facing each other, where a final edge flip could make some recorded frame
        cross itself."""
        faces = self.level.topo.faces[close]                  # (k, 2, 3)
        normal = face_normals_areas(x, faces.reshape(-1, 3))[0].reshape(-1, 2, 3)
        apart = np.einsum("ij,ij->i", normal[:, 0], normal[:, 1]) < -contact.SAME_SHEET_COS
        self._crowded[faces[apart].ravel()] = True

    def _retreat(self) -> None:
        """Back to the last valid state, and on more gently: half the pressure, half the step.
        After MAX_RETREATS of them the level ends where it is (still valid)."""
        self._rollback()
        self.level.pressure *= 0.5
        self.level.dt *= 0.5
        self._retreats += 1
        if self._retreats > MAX_RETREATS:
            self.message = ("the foil kept trying to pass through itself; the last valid state "
                            "is kept. Lower pressure or raise stiffness, or increase resolution.")
            self._stalled = True

    def _smoothing_weight(self, x, settling, mean_edge):
        """How much of the smoothing each vertex takes. In the settle, ``settling`` within an edge
        of a cloud point, where against the guards' put-backs and the snaps it would keep the foil
        chattering for dozens of steps; all of it on foil farther from every point (the membrane
        between a sparse cloud's pins), where it only evens the triangles."""
        if settling >= 1.0:
            return settling
        gap, _ = self.level.obstacles.real_tree.query(
            x, distance_upper_bound=SETTLE_SMOOTHING_REACH * mean_edge,
            workers=parallel.workers(len(x)))
        return np.where(np.isfinite(gap), settling, 1.0)[:, None]

    def _settling(self) -> float:
        """1, or a factor that decays once the finest level has run SETTLE_AFTER iterations."""
        late = self.iteration - self._level_start - SETTLE_AFTER
        if self.level_index < self.plan.subdivisions or late <= 0:
            return 1.0
        return SETTLE_DECAY ** late

    # -- levels ---------------------------------------------------------------------------------
    def _enter_level(self, faces: np.ndarray) -> None:
        topo = Topology.from_faces(faces, len(self.x))
        self.level = Level.build(topo, self.x, self.cloud, self.resolved, self.plan, self.level_index)
        self.containment.enter_level(topo, self.level.around, self.x)
        problem = self.level.time_step_problem(self.resolved)
        if problem:     # the state so far is valid: keep it rather than run into a blow-up
            self.done = True
            self.message = problem

    def _validate(self) -> bool:
        """Exact self-intersection test; a valid state becomes the checkpoint to fall back to."""
        if has_self_intersection(self.x, self.level.topo.faces):
            return False
        self._checkpoint_now()
        return True

    def _checkpoint_now(self) -> None:
        self._checkpoint = (self.iteration, self.stage, self.x.copy(), self.fixed.copy(),
                            self.snapped_point.copy(), self.taken.copy())

    def _rollback(self) -> None:
        iteration, stage, x, fixed, snapped_point, taken = self._checkpoint
        if stage != self.stage:      # never happens: every topology starts from a valid state
            return
        self.x, self.fixed, self.snapped_point, self.taken = x, fixed, snapped_point, taken
        self.v = np.zeros_like(self.x)
        self.containment.survey(self.x)
        keep = [k for k, it in enumerate(self._stats["iteration"]) if it <= iteration]
        self._frames = [self._frames[k] for k in keep]
        for key in self._stats:
            self._stats[key] = [self._stats[key][k] for k in keep]

    def _level_converged(self) -> bool:
        stalled, self._stalled = self._stalled, False
        if self.level_index >= self.plan.subdivisions:
            if stalled:
                self.done = True
                return False
            self.done = True
            self.converged = True
            self.message = f"converged after {self.iteration} iterations."
            return False
        self._record(force=True)
        faces, prolong = subdivide_midpoint(self.level.topo.faces, len(self.x))
        self._refine_state(prolong)
        self.v = np.zeros_like(self.x)
        self.level_index += 1
        self._enter_level(faces)
        self._checkpoint_now()   # subdividing a valid foil keeps it valid: no test needed
        self._retreats = 0
        self._level_start = self.iteration
        self._window = []
        return True

    def _refine_state(self, prolong: sp.csr_matrix) -> None:
        """The state on a refined topology whose new vertices (appended) are midpoints: a
        subdivision's or splits'. The history gains the map, so it still reaches the final mesh."""
        n = len(self.x)
        self._map_state(prolong, np.concatenate([np.arange(n),
                                                 np.full(prolong.shape[0] - n, -1)]))

    def _map_state(self, op: sp.csr_matrix, source: np.ndarray) -> None:
        """The state through the linear map ``op`` of a topology change (a refinement or
        collapses); ``source`` is each new vertex's id before (-1 for a new one, which is free)."""
        self._prolongations.append(op)
        self.stage += 1
        self.x = op @ self.x
        self.v = op @ self.v
        old = source >= 0
        self.fixed = np.where(old, self.fixed[source], False)
        self._crowded = (op @ self._crowded.astype(float)) > 0   # and what lies between
        self.snapped_point = np.where(old, self.snapped_point[source], -1)

    def _remesh(self, mean_edge: float) -> bool:
        """Collapse fin edges, then split stretched ones (the fins' edges are not split: they
        would only collapse again). Whether the topology changed."""
        p, lvl = self.params, self.level
        fin = None
        collapsed = False
        if p.collapse_length:
            fin = contact.facing_vertices(self.x, vertex_normals(self.x, lvl.topo), lvl.topo,
                                          lvl.self_gap(mean_edge))
            if (self.level_index > self.plan.subdivisions - COLLAPSE_LEVELS
                    and (self.level_index == self.plan.subdivisions
                         or self.iteration - self._level_start <= COARSE_COLLAPSE_UNTIL)):
                collapsed, fin = self._collapse_fins(fin)
        split = bool(p.split_length) and self._split_long_edges(fin)
        return collapsed or split

    def _collapse_fins(self, fin: np.ndarray) -> tuple[bool, np.ndarray]:
        """Collapse the short edges of the fins (``collapse``) in a few rounds, each checked
        against the current foil and every recorded frame. A round that would let a point out is
        taken back. Returns whether any stayed, and the fin mask on the vertices that remain."""
        lvl = self.level
        before = None
        changed = False
        for _ in range(COLLAPSE_PASSES):
            out = collapse.collapse_fin_edges(
                self.x, lvl.topo, fin, self.fixed, lvl.split_degree(self.resolved),
                self.params.collapse_length * lvl.foil_spacing, self._history, self._crowded)
            if out is None:
                break
            if before is None:
                self.containment.survey(self.x)
                before = self._outside()
            state = (self.x, self.v, self.fixed, self._crowded, self.snapped_point, lvl.topo)
            self._map_state(out.merge, out.kept)
            self._enter_topology(out.faces)     # surveys every point on the new faces
            if self._outside() > before:
                self._prolongations.pop()
                self.stage -= 1
                self.x, self.v, self.fixed, self._crowded, self.snapped_point, topo = state
                self._enter_topology(topo.faces, topo)
                break
            self.collapses += out.merge.shape[1] - out.merge.shape[0]
            self._faithful_from = self.stage
            self._window = [out.merge @ w for w in self._window]
            fin = fin[out.kept]
            changed = True
        if changed:
            self._checkpoint_now()
        return changed, fin

    def _outside(self) -> int:
        """Points outside the foil (beyond the allowance) at the enclosure guard's last survey."""
        return int(np.count_nonzero(self.containment.depth < -ENCLOSURE_ALLOWANCE))

    def _enter_topology(self, faces: np.ndarray, topo: Topology | None = None) -> None:
        """The level's faces changed within it (splits, collapses): its tables, time step and
        the enclosure guard's bookkeeping follow."""
        lvl = self.level
        lvl.set_topology(topo or Topology.from_faces(faces, len(self.x)))
        lvl.retime(self.resolved)
        self.containment.enter_level(lvl.topo, lvl.around, self.x)

    def _split_long_edges(self, fin: np.ndarray | None) -> bool:
        """Split the level's stretched edges (``refine``); the foil's surface stays where it is,
        so the state just validated stays valid and the checkpoint moves onto the new topology."""
        lvl = self.level
        room = int(SPLIT_GROWTH * planned_vertices(self.plan, self.level_index)) - len(self.x)
        split = refine.split_long_edges(self.x, lvl.topo.faces, lvl.topo.degree,
                                        self.params.split_length
                                        * max(lvl.foil_spacing, self.cloud.spacing),
                                        lvl.split_degree(self.resolved), room, fin)
        if split is None:
            return False
        faces, prolong = split
        self.splits += prolong.shape[0] - prolong.shape[1]
        self._refine_state(prolong)
        self._window = [prolong @ x for x in self._window]   # the drift test goes on across it
        self._enter_topology(faces)
        self._checkpoint_now()
        return True

    def _edge_stiffness(self, rest: np.ndarray) -> np.ndarray:
        """k_ij = k L_ij (so tension does not depend on resolution) times the Appendix A decay."""
        p = self.resolved
        decay = forces.stiffness_decay(self.x, self.level.topo, self.fixed, self.level.foil_spacing,
                                       p.distance_factor_strength, self.radius_of_effectiveness)
        return p.stiffness * rest * decay

    @property
    def radius_of_effectiveness(self) -> float:
        """Appendix A radius, in the unit frame."""
        return forces.radius_of_effectiveness(self.level.foil_spacing,
                                              self.resolved.distance_factor_strength,
                                              self.resolved.snapping_tolerance)

    def _stop_diverged(self) -> StepInfo:
        self._rollback()
        self.done = True
        self.message = ("the dynamics diverged (the foil flew apart); lower time_step or pressure, "
                        "or raise damping. The last valid state is kept.")
        self._record(force=True)
        return self._info(float("nan"), False)

    # -- the finished foil -----------------------------------------------------------------------
    def _flip_edges(self) -> None:
        """Trade the shared edges of triangle pairs that meet at a shallow angle where that raises
        the worst angles (``flips``); kept only if the foil is still free of self-intersection."""
        lvl = self.level
        near_crowd = self._crowded | ((lvl.topo.adjacency @ self._crowded.astype(float)) > 0)
        faces, made = flips.improve_by_flips(self.x, lvl.topo.faces, lvl.obstacles.real,
                                             lvl.obstacles.real_tree, ENCLOSURE_ALLOWANCE,
                                             self._history, near_crowd, self._supports)
        if made == 0 or has_self_intersection(self.x, faces):
            return
        lvl.set_topology(Topology.from_faces(faces, len(self.x)))
        self.flips = made

    def _picks(self, ids: np.ndarray) -> dict[int, sp.csr_matrix]:
        """For each recorded stage (topology: a level, and each split call in it), the sparse rows
        that give the current topology's vertices ``ids`` from that stage's vertices: the
        prolongations of the subdivisions and splits since, composed once from the last back."""
        recorded = {stage for stage, _ in self._frames}
        pick = sp.identity(len(self.x), format="csr")[ids]
        picks = {self.stage: pick} if self.stage in recorded else {}
        for stage in range(self.stage - 1, min(recorded, default=self.stage) - 1, -1):
            pick = (pick @ self._prolongations[stage]).tocsr()
            if stage in recorded:
                picks[stage] = pick
        return picks

    def _history(self, ids: np.ndarray):
        """Positions of the current topology's vertices ``ids`` in each recorded frame: the
        frames of earlier stages through the prolongations since (exact)."""
        picks = self._picks(ids)
        for stage, frame in self._frames:
            yield picks[stage] @ frame.astype(np.float64)

    def _supports(self, ids: np.ndarray) -> list[np.ndarray | None]:
        """For each recorded frame, the (u, 3) vertices of its stage (-1 padded) that the
        vertices ``ids`` are midpoint combinations of (the frame's face they lie in: subdivisions
        and splits only cut faces), or None for frames of the current topology and for frames
        from before a collapse (a collapse moves the surface: the current faces, seen in such a
        frame, need not lie in its faces); one array per stage, shared by its frames."""
        supports = {stage: None if stage == self.stage or stage < self._faithful_from
                    else row_columns(pick) for stage, pick in self._picks(ids).items()}
        return [supports[stage] for stage, _ in self._frames]

    # -- recording ------------------------------------------------------------------------------
    def _record(self, force: bool = False) -> None:
        if not force and self.iteration % self._stride != 0:
            return
        if self._stats["iteration"] and self._stats["iteration"][-1] == self.iteration \
                and self._frames[-1][0] == self.stage:
            return
        lvl = self.level
        lengths = edge_lengths(self.x, lvl.topo.edges)
        nearest = np.full(len(self.x), np.inf)
        np.minimum.at(nearest, lvl.topo.edges[:, 0], lengths)
        np.minimum.at(nearest, lvl.topo.edges[:, 1], lengths)
        min_angle = float(triangle_min_angles(self.x, lvl.topo.faces).min())
        rest = forces.rest_lengths(lengths, self.resolved.rest_length_ratio,
                                   self.resolved.tension_only)
        # The paper's energy (springs and uniform pressure work); the attraction has no potential.
        energy = (forces.spring_energy(self.x, lvl.topo, rest, self._edge_stiffness(rest),
                                       self.resolved.tension_only)
                  + lvl.pressure * enclosed_volume(self.x, lvl.topo.faces))
        self._frames.append((self.stage, self.positions.astype(np.float32)))
        scale = self.cloud.scale
        for key, value in (("iteration", self.iteration), ("level", self.level_index),
                           ("max_displacement", min(self._last_displacement, 1e300) * scale),
                           ("mean_nn_distance", float(nearest.mean()) * scale),
                           ("fixed_count", int(self.fixed.sum())), ("min_angle", min_angle),
                           ("energy", energy)):
            self._stats[key].append(value)
        if len(self._frames) > self.memory.max_frames:
            self._thin_frames()

    def _thin_frames(self) -> None:
        """Keep every other frame (always the first and the last) and double the stride."""
        keep = list(range(0, len(self._frames) - 1, 2)) + [len(self._frames) - 1]
        self._frames = [self._frames[i] for i in keep]
        for key in self._stats:
            self._stats[key] = [self._stats[key][i] for i in keep]
        self._stride *= 2

    def _info(self, displacement: float, topology_changed: bool) -> StepInfo:
        return StepInfo(self.iteration, self.level_index, displacement, int(self.fixed.sum()),
                        len(self.x), topology_changed, self.done)

    def result(self) -> WrapResult:
        """The foil now and every recorded frame expressed on the current topology."""
        frames = np.empty((len(self._frames), len(self.x), 3), dtype=np.float32)
        for k, mapped in enumerate(self._history(np.arange(len(self.x)))):
            frames[k] = mapped
        return WrapResult(
            vertices=self.positions, faces=self.level.topo.faces.copy(), frames=frames,
            fixed=self.fixed.copy(), stats={k: np.asarray(v) for k, v in self._stats.items()},
            converged=self.converged, iterations=self.iteration,
            message=" ".join(filter(None, [self.message or "running",
                                           budget.fitted_note(self.params, self.memory)])),
            radius_of_effectiveness=self.radius_of_effectiveness * self.cloud.scale,
            params=self.resolved.in_cloud_units(self.params, self.cloud.scale),
            snapped_point=self.snapped_point.copy(), unguarded=self.containment.lost.copy(),
            collapses=self.collapses, edge_flips=self.flips)


def _clip_rows(d: np.ndarray, cap: float) -> np.ndarray:
    """Scale rows of ``d`` longer than ``cap`` down to ``cap``: no vertex jumps past a contact."""
    length = norms(d)
    return d * np.minimum(1.0, cap / np.maximum(length, 1e-300))[:, None]


def wrap(points, params: FoilParams | None = None, callback=None) -> WrapResult:
    """Wrap ``points`` ((N, 3) array-like) in a closed foil; ``callback(StepInfo)`` sees every step."""
    sim = FoilSimulation(points, params)
    for info in sim.steps():
        if callback is not None:
            callback(info)
    return sim.result()
