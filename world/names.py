"""Names of the MJCF elements the code relies on; ids are looked up once, at load."""

COP_BODY = "cop"
ROBBER_BODY = "robber"
COP_BASE_GEOM = "cop_base"
ROBBER_BASE_GEOM = "robber_base"
ROBBER_TOWER_GEOM = "robber_tower"
COP_CAMERA = "cop_camera"
OVERHEAD_CAMERA = "overhead"

BOUNDS_SITE = "map_bounds"
ROOM_SITE_PREFIX = "room_"
LANDMARK_GEOM_PREFIX = "landmark_"
WALL_GEOM_PREFIX = "wall_"
OUTER_WALL_GEOM_PREFIX = "outer_wall_"
SECURITY_CAMERA_PREFIX = "security_"
FRONT_SITE_PREFIX = "front_"  # front_<landmark slug>: the midpoint of the landmark's front face

# <custom> data of a scene
BELIEF_GRID_NUMERIC = "belief_grid"  # rows cols cell_size
PRIOR_NUMERIC = "prior_mixture"  # per component: weight mean_x mean_y variance_x variance_y
COP_START_NUMERIC = "cop_start"  # x y yaw_deg; without it, the cop body's position, facing +x
QUESTIONS_TEXT = "questions"  # "near landmark_desk; inside room_study; ..."; questions_<set>: another set
