"""The paper's box (Results section): 8 cube corners and 4 points slightly inside the centres of the
4 side faces (85% of the half-width), wrapped from the enclosing sphere.

    python demo_scenes/paper_box.py [--out DIR] [--resolution 640x480]
    blender -b --python demo_scenes/paper_box.py -- [--out DIR]
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository root

from demo_scenes._common import DemoScene, guide_lines, main, points_object  # noqa: E402
from foil_addon.core import FoilParams
from foil_testkit import clouds

HALF_WIDTH = 1.0


def build(context):
    points = clouds.paper_box(HALF_WIDTH).points
    corners = points[:8]
    # the box's 12 edges: corner pairs that differ in exactly one coordinate
    edges = [(i, j) for i in range(8) for j in range(i + 1, 8)
             if (abs(corners[i] - corners[j]) > 1e-9).sum() == 1]
    guide_lines(context, "Box_edges", corners, edges, radius=0.006 * HALF_WIDTH)
    return points_object(context, "PaperBox", points)


SCENE = DemoScene(
    name="paper_box",
    title="the paper's box: 8 corners + 4 side-face points at 85%",
    build=build,
    params=FoilParams(),
    view=(-62.0, 24.0),
    point_radius=0.012,
)

if __name__ == "__main__":
    main(SCENE)
