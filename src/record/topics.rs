//! Topic names of the run log, and the checks on the parts callers choose.

/// Frame transforms of the robot's links and of every camera (`foxglove.FrameTransforms`).
pub const TF: &str = "/tf";
/// The robot's link geometry, locked to the link frames (`foxglove.SceneUpdate`).
pub const ROBOT_GEOMETRY: &str = "/robot/geometry";
/// The robot's joint values (`foxglove.JointStates`).
pub const JOINT_STATES: &str = "/robot/joint_states";
/// The tool point's path along the last recorded trajectory (`foxglove.SceneUpdate`).
pub const TRAJECTORY_PATH: &str = "/robot/trajectory";
/// The last recorded trajectory's joint values (`imagine_tamp.JointTrajectory`, JSON).
pub const TRAJECTORY_JOINTS: &str = "/robot/trajectory/joints";
/// The ghost target (`foxglove.SceneUpdate`).
pub const GHOST: &str = "/belief/ghost";
/// The particles (`foxglove.PointCloud` with fields `x, y, z, weight`).
pub const PARTICLES: &str = "/belief/particles";
/// Prefix of every camera topic: `/cameras/<name>/…`.
pub const CAMERAS_PREFIX: &str = "/cameras";
/// Prefix of planner event topics: `/planner/<topic>`.
pub const PLANNER_PREFIX: &str = "/planner";

/// The topic of one of camera `name`'s streams (`frustum`, `calibration`, `rgb`, `depth`,
/// `segmentation`, `detection`).
pub fn camera_topic(name: &str, stream: &str) -> String {
    format!("{CAMERAS_PREFIX}/{name}/{stream}")
}

/// The topic of planner events called `topic`.
pub fn planner_topic(topic: &str) -> String {
    format!("{PLANNER_PREFIX}/{topic}")
}

/// Why a name chosen by a caller cannot be (part of) a topic.
pub(crate) fn check_segment(segment: &str) -> Result<(), &'static str> {
    if segment.is_empty() {
        return Err("a name between slashes is empty");
    }
    if !segment
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
    {
        return Err("only ASCII letters, digits, `_`, `-` and `.` may appear between slashes");
    }
    Ok(())
}

/// Checks a camera name: one topic segment.
pub(crate) fn check_camera_name(name: &str) -> Result<(), &'static str> {
    if name.contains('/') {
        return Err("a camera name is one topic level and cannot contain `/`");
    }
    check_segment(name)
}

/// Checks a topic given whole: `/a/b/…`.
pub(crate) fn check_topic(topic: &str) -> Result<(), &'static str> {
    let Some(rest) = topic.strip_prefix('/') else {
        return Err("a topic starts with `/`");
    };
    rest.split('/').try_for_each(check_segment)
}

/// Checks a planner event topic: `a` or `a/b` under `/planner/`.
pub(crate) fn check_relative_topic(topic: &str) -> Result<(), &'static str> {
    if topic.starts_with('/') {
        return Err("an event topic is relative to `/planner/` and cannot start with `/`");
    }
    topic.split('/').try_for_each(check_segment)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topic_checks_accept_plain_names_and_reject_odd_ones() {
        assert!(check_topic("/scene/truth").is_ok());
        assert!(check_topic("scene/truth").is_err());
        assert!(check_topic("/scene//truth").is_err());
        assert!(check_topic("/scene/").is_err());
        assert!(check_topic("/scene/tr uth").is_err());
        assert!(check_camera_name("hand").is_ok());
        assert!(check_camera_name("hand/left").is_err());
        assert!(check_camera_name("").is_err());
        assert!(check_relative_topic("iteration").is_ok());
        assert!(check_relative_topic("search/skeletons").is_ok());
        assert!(check_relative_topic("/iteration").is_err());
        assert_eq!(planner_topic("outcome"), "/planner/outcome");
        assert_eq!(camera_topic("hand", "rgb"), "/cameras/hand/rgb");
    }
}
