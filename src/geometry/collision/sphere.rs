//! Robot collision spheres placed in the world.

use nalgebra::{Matrix3, Point3, Vector3};

use crate::geometry::pose::Pose;
use crate::robot::{KinematicsError, LinkId, LinkSphere, RobotModel};

/// A collision sphere in world coordinates, tagged with the link carrying it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorldSphere {
    /// Centre in the world frame.
    pub center: Point3<f64>,
    /// Radius in metres.
    pub radius: f64,
    /// The link it belongs to.
    pub link: LinkId,
}

impl WorldSphere {
    /// A sphere on `link`.
    pub fn new(center: Point3<f64>, radius: f64, link: LinkId) -> Self {
        Self {
            center,
            radius,
            link,
        }
    }
}

/// Places link-frame spheres in the world: `base * link_poses[link] * center`.
///
/// `link_poses` are in the robot's root frame (as `RobotModel::link_poses` returns them) and
/// `base` is where the root stands (`Scene::robot_base`). Spheres on links without a pose are
/// skipped. `out` is cleared and reused, so a caller in a loop does not allocate.
///
/// Each link's world pose is turned into a rotation matrix once, when its first sphere comes
/// (a link's spheres are listed together): a matrix product per sphere costs a third of the
/// two quaternion rotations it replaces, and this runs for every configuration checked.
pub fn spheres_in_world(
    base: &Pose,
    link_poses: &[Pose],
    spheres: &[LinkSphere],
    out: &mut Vec<WorldSphere>,
) {
    out.clear();
    out.reserve(spheres.len());
    let mut frame: Option<(LinkId, Matrix3<f64>, Vector3<f64>)> = None;
    for s in spheres {
        let (rotation, translation) = match frame {
            Some((link, r, t)) if link == s.link => (r, t),
            _ => {
                let Some(link_pose) = link_poses.get(s.link.0) else {
                    continue;
                };
                let world = base * link_pose;
                let r = world.rotation.to_rotation_matrix().into_inner();
                let t = world.translation.vector;
                frame = Some((s.link, r, t));
                (r, t)
            }
        };
        out.push(WorldSphere::new(
            Point3::from(rotation * s.center.coords + translation),
            s.radius,
            s.link,
        ));
    }
}

/// The collision spheres of `model` at configuration `q` with its root at `base`, and the
/// link poses (root frame) they were placed from; the model's error for a bad `q`.
pub fn robot_spheres_at(
    model: &RobotModel,
    base: &Pose,
    q: &[f64],
) -> Result<(Vec<WorldSphere>, Vec<Pose>), KinematicsError> {
    let poses = model.link_poses(q)?;
    let mut spheres = Vec::new();
    spheres_in_world(base, &poses, model.collision_spheres(), &mut spheres);
    Ok((spheres, poses))
}
