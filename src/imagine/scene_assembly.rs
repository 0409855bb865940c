//! Building a scene whose objects keep the ids they have in the executor's world.
//!
//! Plans name objects by [`ObjectId`] and the executor grasps by id, so an imagined scene must
//! give every object the id the executor's segmentation labels it with. [`ObjectSet`] hands out
//! ids in insertion order and never reuses them; the assembler therefore inserts objects in id
//! order and fills the gaps with placeholders that it removes again, which leaves exactly the
//! requested ids taken.
//!
//! [`ObjectSet`]: crate::geometry::ObjectSet

use std::collections::BTreeMap;

use crate::geometry::{ObjectId, Scene, SceneObject, Shape};

use super::error::ImagineError;

/// The objects of a scene to be, by the id each must receive.
#[derive(Clone, Debug, Default)]
pub(crate) struct SceneAssembly {
    objects: BTreeMap<ObjectId, SceneObject>,
}

impl SceneAssembly {
    /// The fixture parts of `frame` at their ids (the frame's other objects are left out).
    pub(crate) fn with_fixtures_of(frame: &Scene) -> Self {
        Self {
            objects: frame
                .objects()
                .filter(|o| o.is_fixture())
                .map(|o| (o.id(), o.clone()))
                .collect(),
        }
    }

    /// Claims `id` for `object`; fails when the id is already claimed.
    pub(crate) fn insert(&mut self, id: ObjectId, object: SceneObject) -> Result<(), ImagineError> {
        if let Some(first) = self.objects.get(&id) {
            return Err(ImagineError::IdConflict {
                id,
                first: first.name().to_owned(),
                second: object.name().to_owned(),
            });
        }
        self.objects.insert(id, object);
        Ok(())
    }

    /// The scene: `frame`'s name, fixtures, regions, camera and robot, with the claimed objects
    /// at their ids and `target` as its target (when it is among them).
    pub(crate) fn build(
        self,
        frame: &Scene,
        target: Option<ObjectId>,
    ) -> Result<Scene, ImagineError> {
        let mut scene = Scene::new(frame.name());
        scene.fixtures = frame.fixtures.clone();
        scene.regions = frame.regions.clone();
        scene.camera = frame.camera;
        scene.robot_base = frame.robot_base;
        scene.robot_urdf = frame.robot_urdf.clone();
        scene.robot_urdf_as_written = frame.robot_urdf_as_written.clone();
        scene.source = frame.source.clone();
        let mut placeholders = Vec::new();
        let mut next = 0u32;
        for (id, object) in self.objects {
            while next < id.0 {
                // Names with a control character cannot come from a scene file or a label.
                let placeholder = SceneObject::new(
                    format!("\u{1}imagine-placeholder/{next}"),
                    Shape::Sphere { radius: 1e-3 },
                    Default::default(),
                );
                let taken = scene
                    .objects
                    .insert(placeholder)
                    .map_err(ImagineError::scene("reserving an object id"))?;
                placeholders.push(taken);
                next += 1;
            }
            let name = object.name().to_owned();
            let taken = scene
                .objects
                .insert(object)
                .map_err(ImagineError::scene(format!(
                    "adding `{name}` to the imagined scene"
                )))?;
            debug_assert_eq!(taken, id);
            next = id.0 + 1;
        }
        for id in placeholders {
            scene.objects.remove(id);
        }
        let target = target.filter(|id| scene.object(*id).is_some());
        scene
            .set_target(target)
            .map_err(ImagineError::scene("naming the imagined scene's target"))?;
        Ok(scene)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose::pose_from_translation;

    #[test]
    fn objects_keep_their_ids_and_gaps_stay_free() {
        let mut frame = Scene::new("frame");
        let a = frame
            .insert(SceneObject::new(
                "a",
                Shape::cuboid(0.1, 0.1, 0.1),
                Default::default(),
            ))
            .unwrap();
        let b = frame
            .insert(SceneObject::new(
                "b",
                Shape::cuboid(0.1, 0.1, 0.1),
                Default::default(),
            ))
            .unwrap();
        let mut assembly = SceneAssembly::with_fixtures_of(&frame);
        let far = ObjectId(7);
        let moved = SceneObject::new(
            "b",
            Shape::cylinder(0.05, 0.1),
            pose_from_translation(1.0, 0.0, 0.0),
        );
        assembly.insert(b, moved).unwrap();
        assembly
            .insert(
                far,
                SceneObject::new("new", Shape::cuboid(0.1, 0.1, 0.1), Default::default()),
            )
            .unwrap();
        assert!(
            assembly
                .insert(
                    far,
                    SceneObject::new("x", Shape::cuboid(0.1, 0.1, 0.1), Default::default())
                )
                .is_err()
        );
        let scene = assembly.build(&frame, Some(far)).unwrap();
        assert!(scene.object(a).is_none());
        assert_eq!(scene.object(b).unwrap().name(), "b");
        assert!(matches!(
            scene.object(b).unwrap().shape(),
            Shape::Cylinder { .. }
        ));
        assert_eq!(scene.object(far).unwrap().name(), "new");
        assert_eq!(scene.objects().len(), 2);
        assert_eq!(scene.target().map(SceneObject::id), Some(far));
    }
}
