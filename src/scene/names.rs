//! Names shared by the generated MJCF and the code that reads the simulation back.

pub const TARGET: &str = "target";
pub const HAND: &str = "hand";
pub const OBJECT: &str = "object";
pub const FINGER_LEFT: &str = "finger_left";
pub const FINGER_RIGHT: &str = "finger_right";
pub const TCP_SITE: &str = "tcp";
pub const GRIPPER_MOUNT: &str = "gripper_mount";
