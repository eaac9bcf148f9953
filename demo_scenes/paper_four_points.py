"""The paper's 4 coplanar points alone (the side-face points of the box, without its corners): a
flat rhombus that a closed foil can only approach as a thin double sheet (a "pillow").

    python demo_scenes/paper_four_points.py [--out DIR] [--resolution 640x480]
    blender -b --python demo_scenes/paper_four_points.py -- [--out DIR]
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository root

from demo_scenes._common import DemoScene, guide_lines, main, points_object  # noqa: E402
from foil_addon.core import FoilParams
from foil_testkit import clouds


def build(context):
    points = clouds.paper_four_points().points  # +x, -x, +y, -y at 0.85
    guide_lines(context, "Rhombus_outline", points, [(0, 2), (2, 1), (1, 3), (3, 0)], radius=0.005)
    return points_object(context, "FourPoints", points)


SCENE = DemoScene(
    name="paper_four_points",
    title="the paper's 4 coplanar points alone",
    build=build,
    params=FoilParams(),
    view=(-35.0, 32.0),
    point_radius=0.02,
)

if __name__ == "__main__":
    main(SCENE)
