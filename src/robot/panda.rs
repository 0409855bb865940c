//! The shipped Franka Emika Panda model (`assets/robots/panda/panda.urdf`, embedded).

use super::model::RobotModel;
use super::urdf::UrdfLoader;

/// The Panda URDF text, embedded so the binary works from any directory.
pub const PANDA_URDF: &str = include_str!("../../assets/robots/panda/panda.urdf");

/// Label used in errors about the embedded URDF.
pub const PANDA_URDF_SOURCE: &str = "<embedded assets/robots/panda/panda.urdf>";

/// Name of the tool-centre-point link (between the fingertips).
pub const PANDA_TCP_LINK: &str = "panda_hand_tcp";

/// Name of the flange link.
pub const PANDA_FLANGE_LINK: &str = "panda_link8";

/// Franka's "ready" pose for the seven arm joints (fingers not included).
pub const PANDA_READY_ARM: [f64; 7] = [
    0.0,
    -std::f64::consts::FRAC_PI_4,
    0.0,
    -3.0 * std::f64::consts::FRAC_PI_4,
    0.0,
    std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_4,
];

/// Acceleration limits of joints 1–7 in rad/s² (datasheet; URDF cannot express them).
pub const PANDA_ACCELERATION_LIMITS: [f64; 7] = [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0];

/// The datasheet acceleration limit of the joint called `name` (`panda_joint1`…`panda_joint7`),
/// rad/s²; `None` for any other joint.
pub fn panda_acceleration_limit(name: &str) -> Option<f64> {
    name.strip_prefix("panda_joint")
        .and_then(|k| k.parse::<usize>().ok())
        .and_then(|k| k.checked_sub(1))
        .and_then(|k| PANDA_ACCELERATION_LIMITS.get(k).copied())
}

/// Link pairs excluded from self-collision checks beyond the automatic adjacency list
/// (links welded by fixed joints, and links joined by one movable joint).
///
/// Why each is safe to skip: the arm's links two joints apart are held apart by the
/// kinematics (the joint between them only spins the middle link about an axis both
/// lie on, or the elbow offsets of 82.5 mm keep the shells apart over the whole
/// joint-4 range), and the hand and fingers cannot reach link 6 past link 7's housing.
pub const PANDA_EXTRA_SELF_COLLISION_IGNORE: [(&str, &str); 12] = [
    ("panda_link0", "panda_link2"),
    ("panda_link1", "panda_link3"),
    ("panda_link2", "panda_link4"),
    ("panda_link3", "panda_link5"),
    ("panda_link4", "panda_link6"),
    ("panda_link5", "panda_link7"),
    ("panda_link6", "panda_link8"),
    ("panda_link6", "panda_hand"),
    ("panda_link6", "panda_hand_tcp"),
    ("panda_link6", "panda_leftfinger"),
    ("panda_link6", "panda_rightfinger"),
    ("panda_leftfinger", "panda_rightfinger"),
];

impl RobotModel {
    /// The shipped Panda: 8 configuration values (joints 1–7, then `panda_finger_joint1`;
    /// `panda_finger_joint2` mimics it), 64 collision spheres, primitive visuals, no meshes.
    ///
    /// The embedded URDF is covered by tests, so a failure here is a build defect; it is
    /// still reported, not panicked on.
    pub fn try_panda() -> Result<RobotModel, super::error::RobotError> {
        let loaded = UrdfLoader::new().load_str(PANDA_URDF, PANDA_URDF_SOURCE, None)?;
        let mut model = loaded.model;
        model.add_self_collision_ignore(&PANDA_EXTRA_SELF_COLLISION_IGNORE);
        Ok(model)
    }

    /// The shipped Panda (see [`RobotModel::try_panda`]).
    #[allow(clippy::expect_used)]
    pub fn panda() -> RobotModel {
        // The text is compiled in and parsed by the test suite; it cannot vary at run time.
        Self::try_panda().expect("the embedded Panda URDF is valid")
    }
}
