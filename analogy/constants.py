"""Every tolerance and default of the engine, in one place (like trimesh's ``constants.tol``).

Three frozen objects; code reads ``TOL.contact_mm``, ``DEFAULTS.top_rotations`` or ``LIMITS.mtl_bytes``
and never writes the number inline; the command line's help prints the values
from here. Each field says its unit and why it has that value.

Physics parameters (strokes, forces, effector sizes) are not here: they are
documented, with their sources, in :mod:`sim.params`.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Tolerances:
    """Geometric tolerances of the analogy core.

    contact_mm          two surfaces closer than this touch (mm, converted to the
                        scene's unit): the original tool's ``min_distance = 3``.
    contact_coplanar    a closed neighbour blocks a side only if its material reaches
                        beyond this fraction of the contact tolerance: faces coplanar
                        with the side (walls fused at a corner, bottoms level to 1e-4 mm
                        as 3D Builder exports them) are not in the way.
    contact_inward      an open neighbour (no inside) touches when it crosses the side
                        up to this fraction of the tolerance inside the object.
    contact_relative    floor of both margins, relative to the object's coordinates, so
                        faces in contact still touch with tolerance 0 despite rounding.
    contact_cells       grid cells along a side's long edge in exact contact analysis:
                        56 keeps a blocked fraction within about 2 % and a 100k-triangle
                        scene under a second.
    flat_ratio          an object is flat (refused) when its thinnest extent is below this
                        fraction of its largest: a sheet of paper (0.1 of 300 mm, 3e-4) is solid.
    teach_point_mm      a taught point may lie this far off the target's box surface (mm) ...
    teach_point_relative ... or this fraction of the box diagonal, if larger.
    near_gap_mm         built scenes: faces closer than this without touching look like a
                        modelling program's float noise (the reference scenes have 0.0004 mm).
    json_zero           numbers below this (scene units, or unitless) are printed as 0.0 in
                        JSON, so -0.0 and float noise give stable bytes.
    max_coordinate      the largest magnitude a coordinate, size or vector component may have
                        anywhere it is read (scene files, knowledge, task files, answers), in
                        scene units: 1e9 is 1000 km in mm, far beyond any scene, yet float64
                        still resolves 1e-7 there and products of three such numbers (volumes,
                        cross products) stay below 1e28, so nothing downstream overflows.
                        Near 1e307 sizes overflowed to infinity and physics failed.
    min_vector          the largest component of a force vector must be at least this (unitless):
                        vectors are kept and printed as taught, not normalised, and JSON prints
                        numbers below json_zero as 0, so a shorter vector would print as zero
                        and its norm could underflow (1e-320 squared is 0).

    Scene generator (:mod:`analogy.generate`):

    gen_min_gap_mm      two facing sides of a generated scene touch (gap 0) or are at least
                        this far apart (mm); all generated lengths lie on a grid of this step.
                        Below it, a gap looks like float noise to the contact analysis.
    gen_near_gap_mm     near-gap threshold (mm) handed to the generator's physics check: just
                        under gen_min_gap_mm, so a real 0.5 mm gap passes despite float noise.
    gen_goal_fraction   a goal face counts as exposed when at least this fraction of its ray
                        samples is clear: the generator's measure and the physics goal check's
                        default (``sim.params.CheckParams.fraction`` is this value).
    gen_goal_clearance_mm ... clear for this distance (mm) along the face's outward normal
                        (``CheckParams.clearance_mm``).
    gen_goal_grid       rays per face side, grid x grid rays sample a face (``CheckParams.grid``).
    gen_goal_inside_mm  rays start this far inside the face (mm; at most a quarter of the
                        target's thickness); ``sim.goal.RAY_START_INSIDE_M`` is this in metres.
    gen_goal_margin_mm  the generator counts a ray as blocked only if it meets an object within
                        the clearance less this margin (mm): stricter than the physics check by the
                        drift a scene may show while settling and still be at rest (0.5 mm), so
                        settling cannot expose a face the generator saw blocked.
    gen_cloud_spacing_mm mean spacing (mm) of the surface samples of ``generate --as-cloud``: one
                        point per 4 x 4 mm, coarser than a depth camera at arm's length (about
                        1 mm), which keeps a shelf scene to some 10^5 points, yet a 12 mm bread
                        slice still gets points across its narrowest face.
    gen_cloud_min_points ... and at least this many points per object, however small.

    Oriented boxes and point clouds (:mod:`analogy.oriented`, :mod:`analogy.clouds`):

    box_aligned_rad     an upright object's box keeps the scene's axes (it is its AABB, bit for bit)
                        when its minimal footprint rectangle is turned less than this from them
                        (radians): 1e-7 is float noise of exported coordinates, far below any
                        turn a camera or a person makes (a 300 mm box turned by it moves 0.03 um).
    box_round           a footprint is round (no direction of its own: the box keeps the scene's
                        axes) when the rectangles at 45 degrees from the minimal one and along the
                        scene's axes are within this fraction of its area (unitless): a 32-sided
                        cylinder gives 1 %, a square box 100 %.
    box_tilt            an object is tilted (its box is not upright) when a box along one of its
                        face directions has less than 1 - this of the upright box's volume
                        (unitless): a book leaning 3 degrees gives 0.80, a lying 32-sided
                        cylinder 0.99 (not tilted).
    cloud_min_points    an object's point cloud needs at least this many points (a hull needs 4;
                        20 makes the noise estimate of analogy.clouds meaningful).
    cloud_max_points    reconstruction uses at most this many of an object's points (an evenly
                        spread subset): a hull depends on the extremes, and 20,000 keeps a
                        million-point scene under 2 s.
    cloud_directions    support directions of a reconstructed hull (a Fibonacci lattice on the
                        sphere), for its edges and corners.
    cloud_ring          ... and directions on each great circle about its box's axes: 48 (7.5
                        degrees apart) put a 60 mm can's side within 0.07 mm of its tangent planes.
    cloud_support_rank  a support is the k-th farthest point along its direction: 3 ignores two
                        stray points per direction (a depth camera's flying pixels).
    cloud_face_middle   the noise is measured on the points over this fraction of each box face's
                        half edges (its middle, away from edges and corners).
    cloud_face_points   ... on faces with at least this many such points.
    cloud_tilt          box_tilt for the hull of a noisy cloud (unitless): noise can make a thin
                        plate's hull look a few percent smaller tilted; a book leaning 5 degrees
                        still saves 29 %.
    cloud_band          a face's noise is measured (and its plane fitted) on the points within this
                        many times its first estimate of the noise from where that puts the face:
                        1.5 times a noise of about 3 sigma keeps a Gaussian face's points to 4.5
                        sigma and leaves out the opposite side of a 20 mm board under 2 mm noise.
    cloud_curved        a box face is curved when its points' depths spread more than this times
                        the flattest face's (unitless): a 60 mm can's side under 1 mm noise
                        spreads about 2.3 times its caps, a box's faces within 1.2 of each other.
    cloud_spread_points ... spreads are compared only between faces with this many points (fewer give
                        a median absolute deviation too rough to tell a curve from noise).
    cloud_max_erosion   the noise taken off a hull is at most this fraction of its smallest half
                        size, noise included (a cloud thinner than its noise keeps a solid).
    cloud_box_quantile  a cloud is a box when this share of its points (unitless) lies ...
    cloud_box_sigmas    ... within this many noise standard deviations of the noise-free box's faces
                        (its depth to the nearest face): a Gaussian face puts 95 % within 1.96
                        sigma, a box's scans 2.1 to 2.3 (1 mm noise, 3 mm spacing), a can's 8 to 11
                        (its side runs 0.29 r inside its box's corners). A box is then its six face
                        planes: the extreme points along directions between faces are sparse near
                        an edge, and their supports cut 2 to 6 mm chamfers (a 16 mm slice's bottom
                        face 4 mm wide, on which it tips).
    cloud_cylinder_sigmas  a cloud that is no box is a cylinder about one of its box's axes when the
                        side points' distances to the circle fitted to them spread (1.4826 median
                        absolute deviations) less than this many noise standard deviations: a can
                        under 1 mm noise 1.0 to 1.2, a square's best circle 0.07 r (2.5 mm at r = 36
                        mm), and the circle is closer to them (median) than the box's four side
                        faces are (under 2 mm noise a 30 mm can's side lies within 3.5 sigma of
                        its box, so the cylinder is tried first). A cylinder is its fitted circle's
                        tangent planes and its caps, so its footprint is round (TOL.box_round)
                        whatever the noise.
    box_support_mm      a round object (a can) stands on an object whose top is within this of its
                        bottom (mm), and takes that object's turn about up: built and generated
                        scenes touch exactly, exported ones to 1e-4 mm.
    box_tilt_candidates face directions (largest groups of triangle normals) tried for a tilted box.
    box_normal_group    triangle normals equal to this (unitless, per component) are one face
                        direction when looking for a tilted box.

    Evaluation (:mod:`analogy.copies`):

    near_copy_relative  leave-one-out also leaves out an example whose target is the scene's
                        target box, under one of the 24 rotations, with every extent within
                        this fraction of the larger of the two (both in mm), in the same
                        contacts. 5 %: a copy re-modelled by hand or scanned is caught (a scan
                        with 1 mm noise reconstructs a box's faces within 1 mm,
                        tests/analogy/test_clouds.py: 5 % of a 40 mm extent), and two objects
                        made different on purpose are not: over the shipped knowledge (13
                        taught, 40 learned examples) 1 % and 5 % find the same two pairs
                        (box-corner-2 / -3 and cans-shelf / -2, equal to the mm), while 10 %
                        pairs two different generated cans (56 x 136.5 and 54 x 128 mm, 6 %).
    """

    contact_mm: float = 3.0
    contact_coplanar: float = 0.01
    contact_inward: float = 0.1
    contact_relative: float = 1e-9
    contact_cells: int = 56
    flat_ratio: float = 1e-6
    teach_point_mm: float = 3.0
    teach_point_relative: float = 0.02
    near_gap_mm: float = 0.01
    json_zero: float = 1e-9
    gen_min_gap_mm: float = 0.5
    gen_near_gap_mm: float = 0.499
    gen_goal_fraction: float = 0.5
    gen_goal_clearance_mm: float = 10.0
    gen_goal_grid: int = 8
    gen_goal_inside_mm: float = 0.5
    gen_goal_margin_mm: float = 0.5
    gen_cloud_spacing_mm: float = 4.0
    gen_cloud_min_points: int = 200
    max_coordinate: float = 1e9
    min_vector: float = 1e-6
    box_aligned_rad: float = 1e-7
    box_round: float = 0.02
    box_tilt: float = 0.05
    box_tilt_candidates: int = 12
    box_support_mm: float = 1.0
    cloud_min_points: int = 20
    cloud_max_points: int = 10000
    cloud_directions: int = 96
    cloud_ring: int = 48
    cloud_support_rank: int = 3
    cloud_face_middle: float = 0.6
    cloud_face_points: int = 30
    cloud_tilt: float = 0.15
    cloud_band: float = 1.5
    cloud_curved: float = 1.8
    cloud_spread_points: int = 80
    cloud_max_erosion: float = 0.8
    cloud_box_quantile: float = 0.95
    cloud_box_sigmas: float = 3.5
    cloud_cylinder_sigmas: float = 1.6
    box_normal_group: float = 1e-6
    near_copy_relative: float = 0.05


@dataclass(frozen=True)
class Limits:
    """Sizes of inputs that are read whole, and of what an error message echoes back.

    mtl_bytes      a material library (colours only) larger than this is ignored with a
                   warning: real ones are kilobytes, and /dev/zero would fill memory.
    answers_bytes  a teach ``--answers`` file holds a few short lines; a larger one is refused.
    echo_chars     a value quoted in an error message is cut to about this many characters,
                   so a 5 MB name gives a one-line error.
    echo_items     lists quoted in an error message (valid object names) show this many items.
    max_objects    objects in one scene: contact analysis measures every object against its neighbours
                   (benchmarks/bench_inspect.py times 10,000 small objects); the shipped scenes hold 3
                   to 11, a packed bin some hundreds. Counted as a file is read, so a file of a
                   million objects is refused before they are built.
    workers        worker processes of eval and learn: each is a Python process with pybullet and
                   the knowledge (some 150 MB), and a scene is the smallest job, so more workers
                   than this only fill memory.
    budget         trials per operation a command may be given (--budget): the search baseline's
                   dense sweep is 972; beyond it the random baseline alone asks hours of physics
                   per scene.
    fit_samples    weight vectors fit-weights tries: each is scored on every training scene (about
                   half a millisecond a scene with the shipped knowledge), so 10,000 add some 5 s
                   a scene; more is a search, not a fit.
    toml_depth     arrays and inline tables in a TOML file (task, weights, knowledge) may nest this
                   deep: the deepest any of ours nests is 3 (a vector in an inline table in an array
                   of tables), and tomllib recurses by about three Python frames per level, so 32
                   stays far below Python's 1000-frame limit (50,000 ``[`` raised RecursionError).
    """

    mtl_bytes: int = 8 * 1024 * 1024
    answers_bytes: int = 1024 * 1024
    echo_chars: int = 80
    echo_items: int = 30
    max_objects: int = 10_000
    workers: int = 256
    budget: int = 1000
    fit_samples: int = 10_000
    toml_depth: int = 32


@dataclass(frozen=True)
class Defaults:
    """Defaults of the pipeline's options (every command and the Python API share them).

    top_scenes     source examples kept after scoring (the original's top 3).
    top_rotations  rotations kept per source example (the original's top 3).
    contact        contact analysis: ``exact`` on the meshes, or ``legacy`` (the original's rule).
    scorer         scoring weights: ``legacy`` is Listing A.1 of the dissertation.
    ops            operations simulated by ``--verify``, in this order.
    budget         most trials per operation when verifying: the ranked candidates first
                   (top_scenes x top_rotations = 9), then adaptations of the failed ones;
                   the random baseline gets the same number of samples.
    """

    top_scenes: int = 3
    top_rotations: int = 3
    contact: str = "exact"
    scorer: str = "legacy"
    ops: tuple[str, ...] = ("push", "pull", "spatula")
    budget: int = 15


TOL = Tolerances()
DEFAULTS = Defaults()
LIMITS = Limits()
