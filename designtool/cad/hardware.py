"""Fixed hardware sizes and print settings (mm), in one place. Change them here only."""

PLA_DENSITY_G_CM3 = 1.24
DEFAULT_BED_MM = (250.0, 210.0, 210.0)
MIN_WALL_MM = 2.0

M8_CLEARANCE_D = 8.4  # spacer / tube bolts (Turmell-Bot section 4.3: 8 mm bolts)
M4_CLEARANCE_D = 4.4  # fittings, module mounts and split joints
CABLE_HOLE_D = 3.0  # 1.5 mm cable through an eyelet
BOWDEN_HOLE_D = 5.2  # 5 mm Bowden housing
BOWDEN_BOSS_D = 12.0
BOWDEN_BOSS_H = 10.0
WIRE_EXIT_D = 4.0  # draw-wire exit

PLATE_T = 6.0  # plates and rings
RING_HALF_WIDTH = 12.0  # platform ring: radial half width about the anchor circle
BASE_RING_HALF_WIDTH = 16.0  # shank base ring
SENSOR_RING_HALF_WIDTH = 12.0
MODULE_PAD_R_EXTRA = 12.0  # sensor base pad radius = module radius + this
STRAP_SLOT_LEN = 40.0  # 38 mm strap
STRAP_SLOT_W = 5.0
SLIDER_SLOT_HALF_LEN = 20.0  # centering sliders: +/- 20 mm of travel

FSR_POCKET_D = 20.0  # Interlink FSR 402 (18 mm active area)
FSR_POCKET_DEPTH = 1.0
HEEL_WALL_H = 25.0
HEEL_WALL_T = 4.0
RULER_TICK_MM = 10.0
ENGRAVE_DEPTH = 0.6
ENGRAVE_STROKE = 0.8

MODULE_WALL = 3.0
MODULE_FLOOR = 4.0
MODULE_HEIGHT = 30.0
MODULE_MOUNT_R = 22.0

EYELET_SIZE = (16.0, 14.0, 8.0)
RECONFIG_STEP_DEG = 5.0
JOINT_HALF_WIDTH = 9.0  # lap joint: half width of the overlap band at a split
SEGMENTS_SMALL = 24  # circle segments for holes
SEGMENTS_LARGE = 128  # circle segments for rings
