"""Every case the benchmark runs: THE one place to add a cloud or change what runs where.

Adding a cloud is one line in ``CLOUDS``: a name and its source (and, optionally, the bigger tiers of the
default run it should also appear in). Sources:

* ``"analytic:NAME"``: ``foil_testkit.clouds.NAME(n=..., seed=...)``; ``fixed=True`` clouds such as
  the paper's 12-point box are taken as they are (``NAME()``), never resampled or noised;
* ``"model:FILE"``: ``foil_testkit.clouds.load_model(FILE, n=..., seed=...)``, i.e.
  ``../shared/models/FILE.obj`` (relative to the repository root, or ``$FOIL_MODELS_DIR``) sampled
  area-uniformly; skipped with a message where the file is absent.

Noise is Gaussian with a standard deviation (per coordinate) of the given fraction of the true surface's
bounding-box diagonal, drawn with a fixed seed after sampling (bench/sampling.py ``make_cloud``).

Three modes:

* default (``python bench/run.py``): the ``TIERS`` below, each with a time budget, so that the whole run
  (timed methods, then the figures) finishes in under 20 minutes on this 2-core machine. Every cloud and
  every method is in the first tier (2,000 points); the bigger tiers run fewer clouds and methods.
* ``--all``: the complete matrix, every cloud x ``SIZES`` x ``NOISE`` x every method, no budget (hours).
* ``--quick``: ``QUICK``, what CI runs (under 3 minutes).
"""

from __future__ import annotations

from dataclasses import dataclass

SEED = 7
SIZES = (2_000, 20_000, 200_000)
NOISE = (0.0, 0.005)  # 0.5 % of the bounding-box diagonal


@dataclass(frozen=True)
class CloudSpec:
    name: str
    source: str
    tags: tuple = ()
    """Bigger tiers of the default run this cloud also appears in (see TIERS)."""
    fixed: bool = False
    """A fixed point set: sizes and noise do not apply."""


CLOUDS = [
    CloudSpec("paper_box", "analytic:paper_box", fixed=True),  # 8 corners + 4 side points at 85 %
    CloudSpec("coplanar4", "analytic:paper_four_points", fixed=True),  # those 4 side points alone
    CloudSpec("sphere", "analytic:sphere", tags=("2k-noisy", "20k", "scaling")),
    CloudSpec("l_prism", "analytic:l_prism", tags=("20k",)),
    CloudSpec("star_prism", "analytic:star_prism", tags=("20k",)),
    CloudSpec("torus", "analytic:torus", tags=("2k-noisy", "20k")),
    CloudSpec("bunny", "model:stanford-bunny", tags=("2k-noisy", "20k", "20k-blender", "200k")),
    CloudSpec("spot", "model:spot", tags=("20k-models",)),
    CloudSpec("fandisk", "model:fandisk", tags=("2k-noisy", "20k")),
    CloudSpec("suzanne", "model:suzanne", tags=("20k-models",)),
]

ALL_METHODS = ("foil", "cgal_wrap_2x", "cgal_wrap_4x", "o3d_poisson", "o3d_bpa", "o3d_alpha",
               "pml_poisson", "pml_bpa", "hull", "gn_volume", "shrinkwrap", "gn_sdf")
BLENDER = ("gn_volume", "shrinkwrap", "gn_sdf")  # what artists use instead (bench/blender_methods.py)


@dataclass(frozen=True)
class Tier:
    name: str
    size: int
    noise: float
    methods: tuple
    budget_s: float
    """Seconds in which this tier's peers may start runs; unused time passes on to the foil."""
    foil_budget_s: float
    """Then seconds in which the foil may start runs on the tier's clouds; unused time passes on."""
    tag: str | None = None
    """Only clouds carrying this tag (None: every cloud, fixed ones included)."""


# The default run. Within a tier the peers run first (their cost is known), then the foil on the same
# clouds with its own budget, so a slow foil can neither crowd the peers out nor overrun the run.
# Measured here (one thread each, process start included): the 2k peers take about 75 s, the 2k-noisy
# ones 30 s, the 20k ones 150-240 s (slow hours included), the 200k ones 70-110 s; the foil 3-27 s per
# 2k cloud and 15-135 s per 20k cloud. The figures cost about 1 s per 2k mesh, 7 s per 20k mesh and
# 20-90 s per 200k mesh, two at a time, largest first.
# So 20k runs six clouds with one method per family (PyMeshLab's Poisson is the same screened Poisson
# as Open3D's; alpha shapes and the second ball pivoting stay at 2k), spot and Suzanne with the foil
# and CGAL 4d only (the core issue's targets are stated for every model at 20,000 points), and 200k
# the bunny with CGAL (alpha 4d: 2d takes over a minute there), Open3D's Poisson and the hull. The
# foil on the 200k bunny (about 10 minutes) and its scaling series (about 7) run with --all (the
# series alone: report.SCALING_COMMAND).
# Blender's tools take about 1.3 s a run at 2k (0.9 s of it importing bpy), 2-3 s at 20k; the SDF
# grid nodes, unavailable before Blender 5, cost one process start in all. Their figures are the
# costly part: per 2k mesh about 10 s (Points to Volume, 51,620 triangles on the bunny) and 20 s
# (Shrinkwrap: 30,802 self-intersecting pairs to find), per 20k mesh 56 s and 143 s; so they run on
# every clean 2k cloud and the 20k bunny, and the figures' budget grew by 250 s.
TIERS = (
    Tier("2k", 2_000, 0.0, ALL_METHODS, 155, 180),
    Tier("2k-noisy", 2_000, 0.005, tuple(m for m in ALL_METHODS if m not in BLENDER), 50, 50,
         tag="2k-noisy"),
    Tier("20k", 20_000, 0.0, ("foil", "cgal_wrap_2x", "cgal_wrap_4x", "o3d_poisson", "o3d_bpa", "hull"),
         240, 420, tag="20k"),
    Tier("20k-models", 20_000, 0.0, ("foil", "cgal_wrap_4x"), 15, 160, tag="20k-models"),
    Tier("20k-blender", 20_000, 0.0, BLENDER, 20, 0, tag="20k-blender"),
    Tier("200k", 200_000, 0.0, ("hull", "cgal_wrap_4x", "o3d_poisson"), 120, 0, tag="200k"),
)
METRICS_BUDGET_S = 650  # the figures of every mesh, two at a time (untimed), after the timed runs

# Foil scaling: final vertex counts (FoilParams(target_vertices=...)) on one cloud, time and memory only.
SCALING = {"tag": "scaling", "n": 200_000, "targets": (10_000, 40_000, 160_000), "budget_s": 0,
           "in_default": False}

# Wall-clock limit (seconds) for one method on one cloud, and for the figures of one mesh.
# The peers stay far below these (at most ~60 s, CGAL at 200k); they bound a stuck foil, so that one
# slow cloud cannot use up its tier's whole budget. The foil's slowest 2k clouds took 21-31 s (the
# spot hit a 30 s limit once), and the splits (split_length) made its runs up to 1.5 times longer
# (the 20k spot 1.9 times), hence 60 s there and 200 s at 20k; the foil's budgets grew with them.
# At 0.75 foil vertices per point (0.5 before) the 20k bunny took 147-187 s two at a time, so 300 s.
TIMEOUT_BY_SIZE = {None: 30, 2_000: 60, 20_000: 300, 200_000: 240}
SCALING_TIMEOUT = 600   # the 160k run took 223 s once and passed 240 s the next time

# --quick: what CI runs (under 3 minutes): the foil, CGAL alpha wrapping and the hull at 2,000 points.
QUICK = {
    "clouds": ("paper_box", "sphere", "l_prism", "torus"),
    "size": 2_000,
    "methods": ("foil", "cgal_wrap_2x", "cgal_wrap_4x", "hull"),
    "budget_s": 30,
    "foil_budget_s": 45,
    "scaling": {"tag": "scaling", "n": 20_000, "targets": (1_000, 2_000, 4_000), "budget_s": 20},
    "timeout": 40,
    "metrics_budget_s": 55,
}

# Speed ratios against a baseline measured in the same run: (method, baseline, points).
RATIOS = (("foil", "cgal_wrap_4x", 20_000), ("foil", "cgal_wrap_2x", 20_000),
          ("foil", "o3d_poisson", 20_000), ("foil", "hull", 20_000), ("foil", "cgal_wrap_4x", 2_000),
          ("foil", "cgal_wrap_4x", 200_000))
RATIOS_QUICK = (("foil", "cgal_wrap_4x", 2_000), ("foil", "cgal_wrap_2x", 2_000),
                ("foil", "hull", 2_000))


@dataclass(frozen=True)
class Case:
    cloud: CloudSpec
    n: int | None  # None for fixed clouds
    noise: float
    methods: tuple
    tier: str = "all"

    @property
    def key(self) -> str:
        size = "fixed" if self.n is None else str(self.n)
        noise = "clean" if self.noise == 0 else f"noise{self.noise:g}"
        return f"{self.cloud.name}-{size}-{noise}"


def cloud(name: str) -> CloudSpec:
    return next(c for c in CLOUDS if c.name == name)


# Run order of the peers within a case, cheapest first, so a budget cut drops the fewest rows.
RUN_ORDER = ("hull", "gn_sdf", "shrinkwrap", "gn_volume", "cgal_wrap_4x", "pml_bpa", "o3d_alpha", "o3d_bpa", "cgal_wrap_2x", "pml_poisson",
             "o3d_poisson")


def _split(cases: list[Case], slot: str) -> list[Case]:
    """The peers' runs of ``cases`` in slot ``slot``, then the foil's in ``slot/foil``."""
    rank = {m: i for i, m in enumerate(RUN_ORDER)}
    peers = [Case(c.cloud, c.n, c.noise,
                  tuple(sorted((m for m in c.methods if m != "foil"), key=lambda m: rank.get(m, 99))),
                  slot)
             for c in cases]
    foil = [Case(c.cloud, c.n, c.noise, ("foil",), slot + "/foil") for c in cases if "foil" in c.methods]
    return [c for c in peers if c.methods] + foil


def build(mode: str = "default") -> list[Case]:
    """The cases in run order (smallest first). mode: 'default', 'all' or 'quick'.

    Each case's ``tier`` is the budget slot it runs in (see ``tier_budgets``).
    """
    if mode == "quick":
        out = []
        for spec in CLOUDS:
            if spec.name in QUICK["clouds"]:
                n = None if spec.fixed else QUICK["size"]
                out.append(Case(spec, n, 0.0, QUICK["methods"]))
        return _split(sorted(out, key=lambda c: c.n or 0), "quick")
    if mode == "all":
        out = []
        for spec in CLOUDS:
            if spec.fixed:
                out.append(Case(spec, None, 0.0, ALL_METHODS, "all"))
                continue
            out += [Case(spec, n, s, ALL_METHODS, "all") for n in SIZES for s in NOISE]
        return sorted(out, key=lambda c: (c.n or 0, c.noise))
    out = []
    for tier in TIERS:
        mine = []
        for spec in CLOUDS:
            if tier.tag is None:
                mine.append(Case(spec, None if spec.fixed else tier.size,
                                 0.0 if spec.fixed else tier.noise, tier.methods))
            elif tier.tag in spec.tags and not spec.fixed:
                mine.append(Case(spec, tier.size, tier.noise, tier.methods))
        out += _split(mine, tier.name)
    return out


def tier_budgets(mode: str) -> dict:
    """Seconds per budget slot, in run order (None: no budget)."""
    if mode == "quick":
        return {"quick": QUICK["budget_s"], "quick/foil": QUICK["foil_budget_s"],
                "scaling": QUICK["scaling"]["budget_s"]}
    if mode == "all":
        return {"all": None, "scaling": None}
    out = {}
    for t in TIERS:
        out[t.name] = t.budget_s
        out[t.name + "/foil"] = t.foil_budget_s
    out["scaling"] = SCALING["budget_s"]
    return out


def scaling(mode: str) -> dict:
    return QUICK["scaling"] if mode == "quick" else SCALING


def scaling_cloud(mode: str) -> CloudSpec:
    tag = scaling(mode)["tag"]
    return next(c for c in CLOUDS if tag in c.tags)


def timeout(case_n, mode: str) -> float:
    if mode == "quick":
        return QUICK["timeout"]
    return TIMEOUT_BY_SIZE.get(case_n, 300)


def metrics_budget(mode: str):
    return {"quick": QUICK["metrics_budget_s"], "all": None}.get(mode, METRICS_BUDGET_S)
