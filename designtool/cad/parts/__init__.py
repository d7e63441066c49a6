"""One builder per printable part, parametric in the design record (Turmell-Bot section 4.3), a module per
part family: ``common`` (the part specification, plates, profiles, the platform stack, ring hole geometry),
``ring`` (platform and base rings, anchor posts, eyelets), ``foot`` (bridge, slider, sole plates), ``shank``
(the shank base), ``meter`` (the Turmell-Meter), ``splices`` (splice bars of split parts) and ``actuator``
(cable drums and the actuator unit).

Each builder returns a :class:`PartSpec`: the solid in its own frame (print face on z = 0), the 2D
cuts that the wall rules are checked on (before anything is built into files), its instances in the
assembly (4 x 4 transforms into the shank frame at the neutral pose), the configuration it belongs to
and how it may be split if it is larger than the bed. Ring-shaped parts are centred on the pivot of
their plane (the technician centres them with the sliders / guides), so anchor features sit at
``anchor - pivot``.

The platform stack, from the foot down (shank frame, ``pz`` = sole plane = anchor plane):
sole plates ``[pz - SOLE_T, pz]``, slider, bridge, platform ring. Anchor posts stand on the ring and
put the cable exit at the design's anchor point on the sole plane; the sole plates are notched around
them. See docs/parts.md.
"""
from .common import (CONFIGS, DOWN, Engraving, FLIP_X, POST_BOSS_R, POST_CLAMP_MM, POST_WALL_MM, PartSpec,
    REF_PLATFORM_R_MM, RING_JOINT, SPLICE_BAR_END_R, SPLICE_KEEP_MM, SPLICE_NUT_KEEP_MM, Stack, UP,
    bridge_bolt_angles, bridge_bolts, bridge_height, bridge_width, chord, cut_all, engraving_marks, gap_positions,
    nearest_position, plate_solid, platform_ring_t, polar_angle, post_angles, footprint, post_steps, EYELET_BOSS_R, EYELET_HOLE_D, EYELET_WALL_MM, eyelet_footprint,
    ring_radius, ring_step_deg, stack, tick_mark, translation)  # noqa: F401
from .fairlead import post_footprint, post_hole_boss_r, post_mouth_boss_r, post_mouth_d  # noqa: F401
from .ring import (EYELET_CLAMP_MM, ring_anchor_cuts, RECONF_SPLICE_R_MM, anchor_post, base_eyelet, base_ring_keepouts,
    bridge_half_length, platform_ring, platform_ring_keepouts, reconfigurable_base_ring,
    reconfigurable_platform_ring)  # noqa: F401
from .foot import (BRIDGE_SLOT_HALF, SLIDER_W, SOLE_BOLT_UNDER_R, SOLE_CB_D, SoleGeometry, bridge_span_mm,
    foot_length_setting, platform_bridge, platform_slider, slider_setting_mm, slider_y_bolt, slider_y_travel,
    sole_geometry, sole_origin, sole_plate_fore, sole_plate_heel)  # noqa: F401
from .meter import (anchor_post, platform_ring, reconfigurable_base_ring, reconfigurable_platform_ring, shank_base)  # noqa: F401,F811
from .meter import (EXIT_PLANE_Z, MODULE_HANG_MM, MODULE_SPACER_MM, SENSOR_BASE_Z, meter_clearance_ok, meter_layout,
    marker_arc_builders, marker_points, module_mount_points, mount_points, sensor_base, sensor_module)  # noqa: F401
from .splices import (PART_TRAP_DEPTH_MM, bar_keepouts, bar_style, part_height, splice_bar_placement, splice_joints,
    splice_pocket_d, splice_sinks)  # noqa: F401

BUILDERS = (platform_ring, platform_bridge, platform_slider, sole_plate_heel, sole_plate_fore, anchor_post, shank_base,
            sensor_base, sensor_module, reconfigurable_platform_ring, reconfigurable_base_ring,
            base_eyelet) + marker_arc_builders()
