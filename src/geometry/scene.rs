//! The scene: fixtures, objects, placement regions, the hidden target, camera defaults and
//! the robot's base pose.

use std::path::{Path, PathBuf};

use super::aabb::Aabb;
use super::camera::CameraSettings;
use super::error::SceneError;
use super::fixture::{Fixture, SupportSurface};
use super::object::{ObjectId, SceneObject};
use super::object_set::{ObjectIter, ObjectSet, is_valid_object_name};
use super::pose::Pose;
use super::region::PlacementRegion;

/// Everything the planner knows about the world's geometry.
///
/// Fixtures are kept as parameters and also expanded into static box objects, so
/// [`Scene::objects`] is one flat list of primitives for renderers and collision checking.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    pub(crate) name: String,
    pub(crate) objects: ObjectSet,
    pub(crate) fixtures: Vec<Fixture>,
    pub(crate) regions: Vec<PlacementRegion>,
    pub(crate) target: Option<ObjectId>,
    pub(crate) camera: CameraSettings,
    pub(crate) robot_base: Pose,
    pub(crate) robot_urdf: Option<PathBuf>,
    /// The URDF path as the file wrote it (relative paths stay relative when written back).
    pub(crate) robot_urdf_as_written: Option<String>,
    pub(crate) source: Option<PathBuf>,
}

impl Scene {
    /// An empty scene, robot at the origin, default camera.
    pub fn new(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            ..Self::default()
        }
    }

    /// Reads a scene file; mesh paths are relative to the file's folder.
    pub fn load(path: &Path) -> Result<Self, SceneError> {
        let text =
            crate::bounded_read::read_bounded_string(path, crate::bounded_read::MAX_TEXT_BYTES)
                .map_err(|source| SceneError::Io {
                    path: path.to_path_buf(),
                    source,
                })?;
        let base = path.parent().unwrap_or_else(|| Path::new("."));
        let mut scene = super::scene_file::parse_scene(&text, &path.display().to_string(), base)?;
        scene.source = Some(path.to_path_buf());
        Ok(scene)
    }

    /// Parses scene TOML; `origin_name` names it in errors, and its folder (when it is a
    /// path) anchors relative mesh paths.
    pub fn from_toml_str(text: &str, origin_name: &str) -> Result<Self, SceneError> {
        let base = Path::new(origin_name)
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or_else(|| Path::new("."));
        super::scene_file::parse_scene(text, origin_name, base)
    }

    /// The scene as scene-file TOML (fixtures as parameters, not expanded).
    pub fn to_toml_string(&self) -> String {
        super::scene_file::write_scene(self)
    }

    /// Scene name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The file it was loaded from.
    pub fn source(&self) -> Option<&Path> {
        self.source.as_deref()
    }

    /// Every object (movable ones and fixture parts) in id order.
    pub fn objects(&self) -> ObjectIter<'_> {
        self.objects.iter()
    }

    /// Objects the robot may move.
    pub fn movable_objects(&self) -> impl Iterator<Item = &SceneObject> + '_ {
        self.objects.iter().filter(|o| o.is_movable())
    }

    /// The object container.
    pub fn object_set(&self) -> &ObjectSet {
        &self.objects
    }

    /// The object with this id.
    pub fn object(&self, id: ObjectId) -> Option<&SceneObject> {
        self.objects.get(id)
    }

    /// The object with this name (fixture parts: `shelf/board0`).
    pub fn find(&self, name: &str) -> Option<&SceneObject> {
        self.objects.find(name)
    }

    /// The hidden search target, when the scene names one.
    pub fn target(&self) -> Option<&SceneObject> {
        self.target.and_then(|id| self.objects.get(id))
    }

    /// Names (or clears) the hidden search target.
    pub fn set_target(&mut self, id: Option<ObjectId>) -> Result<(), SceneError> {
        if let Some(id) = id {
            self.objects.get(id).ok_or(SceneError::UnknownObject(id))?;
        }
        self.target = id;
        Ok(())
    }

    /// Moves an object.
    pub fn set_pose(&mut self, id: ObjectId, pose: Pose) -> Result<(), SceneError> {
        self.objects.set_pose(id, pose)
    }

    /// Adds a movable object or any other body. Names must be unique and must not contain `/`.
    pub fn insert(&mut self, object: SceneObject) -> Result<ObjectId, SceneError> {
        if !object.is_fixture() && !is_valid_object_name(object.name()) {
            return Err(SceneError::InvalidName(object.name().to_owned()));
        }
        self.objects.insert(object)
    }

    /// Removes an object (clearing the target if it was the target).
    pub fn remove(&mut self, id: ObjectId) -> Option<SceneObject> {
        let removed = self.objects.remove(id)?;
        if self.target == Some(id) {
            self.target = None;
        }
        Some(removed)
    }

    /// Adds a fixture and its expanded parts.
    pub fn insert_fixture(&mut self, fixture: Fixture) -> Result<(), SceneError> {
        if self.fixtures.iter().any(|f| f.name == fixture.name) {
            return Err(SceneError::DuplicateName(fixture.name));
        }
        for part in fixture.parts() {
            self.objects.insert(
                SceneObject::new(part.name, part.shape, part.pose)
                    .with_colour(fixture.colour)
                    .as_fixture_part(fixture.name.clone()),
            )?;
        }
        self.fixtures.push(fixture);
        Ok(())
    }

    /// Fixtures as parameters.
    pub fn fixtures(&self) -> &[Fixture] {
        &self.fixtures
    }

    /// Every support surface of every fixture.
    pub fn surfaces(&self) -> Vec<SupportSurface> {
        self.fixtures.iter().flat_map(Fixture::surfaces).collect()
    }

    /// Placement regions.
    pub fn regions(&self) -> &[PlacementRegion] {
        &self.regions
    }

    /// The region with this name.
    pub fn region(&self, name: &str) -> Option<&PlacementRegion> {
        self.regions.iter().find(|r| r.name == name)
    }

    /// Adds a placement region (unique name).
    pub fn insert_region(&mut self, region: PlacementRegion) -> Result<(), SceneError> {
        if self.region(&region.name).is_some() {
            return Err(SceneError::DuplicateName(region.name));
        }
        self.regions.push(region);
        Ok(())
    }

    /// Camera defaults.
    pub fn camera(&self) -> &CameraSettings {
        &self.camera
    }

    /// Sets the camera defaults.
    pub fn set_camera(&mut self, camera: CameraSettings) {
        self.camera = camera;
    }

    /// Where the robot's base stands.
    pub fn robot_base(&self) -> &Pose {
        &self.robot_base
    }

    /// Moves the robot's base.
    pub fn set_robot_base(&mut self, pose: Pose) {
        self.robot_base = pose;
    }

    /// The robot description the scene asks for, resolved against the scene file's folder.
    pub fn robot_urdf(&self) -> Option<&Path> {
        self.robot_urdf.as_deref()
    }

    /// Box around every object; `None` for an empty scene.
    pub fn aabb(&self) -> Option<Aabb> {
        self.objects
            .iter()
            .map(SceneObject::aabb)
            .reduce(|a, b| a.merged(&b))
    }

    /// Approximate heap plus inline size of the scene in bytes (for memory budgets).
    pub fn memory_footprint(&self) -> usize {
        let object = std::mem::size_of::<SceneObject>()
            + std::mem::size_of::<Option<SceneObject>>()
            + 2 * std::mem::size_of::<usize>();
        let strings: usize = self
            .objects
            .iter()
            .map(|o| {
                2 * o.name().len()
                    + o.label().map_or(0, str::len)
                    + o.fixture_name().map_or(0, str::len)
            })
            .sum();
        let meshes: usize = self
            .objects
            .iter()
            .filter_map(|o| match o.shape() {
                super::shape::Shape::ConvexMesh(m) => {
                    Some(m.vertices().len() * 24 + m.triangles().len() * 12 + m.planes().len() * 32)
                }
                _ => None,
            })
            .sum();
        std::mem::size_of::<Self>()
            + self.objects.id_bound() * object
            + strings
            + meshes
            + self.fixtures.len() * std::mem::size_of::<Fixture>()
            + self.regions.len() * std::mem::size_of::<PlacementRegion>()
    }
}
