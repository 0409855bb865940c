//! The compact C view of a [`StreamContext`] that plugins get at instantiation.
//!
//! [`WireContext`] owns everything it points to, so a call can carry it to a worker thread
//! and leave it there if the plugin hangs. A purely symbolic context costs no allocation.

use imagine_tamp_plugin_sdk::abi::{
    self, ImtContext, ImtFluent, ImtRegion, ImtSceneObject, ImtStr,
};

use crate::geometry::Shape;

use super::super::context::StreamContext;
use super::codec::{WireValues, pose_array};

/// An owned view of a [`StreamContext`]: the seed, and (unless the context is purely
/// symbolic) the arrays and strings an [`ImtContext`] points to, boxed so they stay put.
#[derive(Debug)]
pub struct WireContext {
    seed: u64,
    parts: Option<Box<ContextParts>>,
}

/// Everything but the seed, laid out for the C view.
#[derive(Debug)]
struct ContextParts {
    flags: u32,
    robot_base: [f64; 7],
    target: ImtStr,
    conf: Vec<f64>,
    objects: Vec<ImtSceneObject>,
    regions: Vec<ImtRegion>,
    fluents: Vec<ImtFluent>,
    _fluent_args: Vec<WireValues>,
    _text: String,
}

// SAFETY: every pointer in the parts points into heap storage this value owns; moving it to
// another thread does not move that storage.
unsafe impl Send for WireContext {}

/// Where a name sits in the text arena until the arena stops growing.
#[derive(Clone, Copy)]
struct Span(usize, usize);

impl Span {
    fn of(text: &mut String, s: &str) -> Span {
        let start = text.len();
        text.push_str(s);
        Span(start, s.len())
    }

    fn view(self, text: &str) -> ImtStr {
        ImtStr {
            ptr: text.as_ptr().wrapping_add(self.0),
            len: self.1,
        }
    }
}

fn shape_code(shape: &Shape) -> (u32, [f64; 3]) {
    match shape {
        Shape::Box { half_extents } => (
            abi::SHAPE_BOX,
            [half_extents.x, half_extents.y, half_extents.z],
        ),
        Shape::Cylinder {
            radius,
            half_height,
        } => (abi::SHAPE_CYLINDER, [*radius, *half_height, 0.0]),
        Shape::Sphere { radius } => (abi::SHAPE_SPHERE, [*radius, 0.0, 0.0]),
        Shape::Capsule {
            radius,
            half_height,
        } => (abi::SHAPE_CAPSULE, [*radius, *half_height, 0.0]),
        Shape::ConvexMesh(_) => {
            let aabb = shape.local_aabb();
            let h = (aabb.maxs - aabb.mins) * 0.5;
            (abi::SHAPE_MESH, [h.x, h.y, h.z])
        }
    }
}

impl WireContext {
    /// The wire view of `ctx`.
    pub fn new(ctx: &StreamContext<'_>) -> WireContext {
        let symbolic = ctx.scene.is_none() && ctx.robot.is_none() && ctx.fluents.is_empty();
        WireContext {
            seed: ctx.seed,
            parts: (!symbolic).then(|| Box::new(ContextParts::new(ctx))),
        }
    }

    /// The C view, valid while `self` is.
    pub fn raw(&self) -> ImtContext {
        let empty = ImtContext {
            struct_size: std::mem::size_of::<ImtContext>() as u32,
            flags: 0,
            seed: self.seed,
            robot_conf: std::ptr::null(),
            robot_conf_len: 0,
            robot_base: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
            objects: std::ptr::null(),
            objects_len: 0,
            regions: std::ptr::null(),
            regions_len: 0,
            target: ImtStr::EMPTY,
            fluents: std::ptr::null(),
            fluents_len: 0,
        };
        let Some(p) = &self.parts else {
            return empty;
        };
        ImtContext {
            flags: p.flags,
            robot_conf: p.conf.as_ptr(),
            robot_conf_len: p.conf.len(),
            robot_base: p.robot_base,
            objects: p.objects.as_ptr(),
            objects_len: p.objects.len(),
            regions: p.regions.as_ptr(),
            regions_len: p.regions.len(),
            target: p.target,
            fluents: p.fluents.as_ptr(),
            fluents_len: p.fluents.len(),
            ..empty
        }
    }
}

impl ContextParts {
    fn new(ctx: &StreamContext<'_>) -> ContextParts {
        let mut text = String::new();
        let mut flags = 0;
        let mut objects = Vec::new();
        let mut regions = Vec::new();
        let mut target = None;
        let mut robot_base = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
        if let Some(scene) = ctx.scene {
            flags |= abi::CONTEXT_HAS_SCENE;
            robot_base = pose_array(scene.robot_base());
            objects = scene
                .objects()
                .map(|o| {
                    let (shape, dimensions) = shape_code(o.shape());
                    let name = Span::of(&mut text, o.name());
                    (
                        name,
                        shape,
                        o.is_movable(),
                        dimensions,
                        pose_array(o.pose()),
                    )
                })
                .collect::<Vec<_>>();
            regions = scene
                .regions()
                .iter()
                .map(|r| {
                    let name = Span::of(&mut text, &r.name);
                    let surface = Span::of(&mut text, &r.surface);
                    (
                        name,
                        surface,
                        pose_array(&r.pose),
                        r.half_extents,
                        r.height_range,
                    )
                })
                .collect::<Vec<_>>();
            target = scene.target().map(|t| Span::of(&mut text, t.name()));
        }
        let mut conf = Vec::new();
        if let Some(robot) = ctx.robot {
            flags |= abi::CONTEXT_HAS_ROBOT;
            conf = robot.conf.clone();
            robot_base = pose_array(&robot.world_from_base);
        }
        let fluent_names: Vec<Span> = ctx
            .fluents
            .iter()
            .map(|f| Span::of(&mut text, &f.predicate))
            .collect();
        let fluent_args: Vec<WireValues> = ctx
            .fluents
            .iter()
            .map(|f| WireValues::encode(&f.args))
            .collect();

        // The text arena is complete: point into it.
        let objects = objects
            .into_iter()
            .map(|(name, shape, movable, dimensions, pose)| ImtSceneObject {
                name: name.view(&text),
                shape,
                movable: u32::from(movable),
                dimensions,
                pose,
            })
            .collect();
        let regions = regions
            .into_iter()
            .map(
                |(name, surface, pose, half_extents, height_range)| ImtRegion {
                    name: name.view(&text),
                    surface: surface.view(&text),
                    pose,
                    half_extents,
                    height_range,
                },
            )
            .collect();
        let fluents = fluent_names
            .iter()
            .zip(&fluent_args)
            .map(|(name, args)| ImtFluent {
                predicate: name.view(&text),
                args: args.as_slice().as_ptr(),
                args_len: args.len(),
            })
            .collect();
        ContextParts {
            flags,
            robot_base,
            target: target.map_or(ImtStr::EMPTY, |t| t.view(&text)),
            conf,
            objects,
            regions,
            fluents,
            _fluent_args: fluent_args,
            _text: text,
        }
    }
}

/// The arguments of fluent `i` of a wire context, for tests.
#[cfg(test)]
fn fluent_args(ctx: &ImtContext, i: usize) -> &[imagine_tamp_plugin_sdk::abi::ImtValue] {
    // SAFETY: test helper over a live `WireContext`.
    unsafe {
        let f = &*ctx.fluents.add(i);
        std::slice::from_raw_parts(f.args, f.args_len)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose::pose_from_translation;
    use crate::geometry::{PlacementRegion, Scene, SceneObject};
    use crate::streams::context::{FluentFact, StreamParams};
    use crate::streams::value::Value;
    use imagine_tamp_plugin_sdk::Context;

    #[test]
    fn the_plugin_sees_the_scene_the_host_has() {
        let mut scene = Scene::new("test");
        let can = scene
            .insert(SceneObject::new(
                "soup-can",
                Shape::cylinder(0.066, 0.1),
                pose_from_translation(0.6, 0.1, 0.55),
            ))
            .unwrap();
        scene
            .insert(SceneObject::new(
                "cereal",
                Shape::cuboid(0.06, 0.19, 0.27),
                pose_from_translation(0.55, -0.1, 0.635),
            ))
            .unwrap();
        scene.set_target(Some(can)).unwrap();
        scene
            .insert_region(PlacementRegion {
                name: "tier1".into(),
                surface: "shelf.tier1".into(),
                pose: pose_from_translation(0.6, 0.0, 0.5),
                half_extents: [0.2, 0.4],
                height_range: [0.0, 0.3],
            })
            .unwrap();
        let params = StreamParams::default();
        let fluents = [FluentFact {
            predicate: "at-pose".into(),
            args: vec![Value::Symbol("cereal".into()), Value::Number(1.0)],
        }];
        let collision = crate::geometry::collision::CollisionWorld::new(&scene);
        let ctx = StreamContext::symbolic(&params, 99)
            .with_scene(&scene, &collision)
            .with_fluents(&fluents);
        let wire = WireContext::new(&ctx);
        let raw = wire.raw();
        assert_eq!(fluent_args(&raw, 0).len(), 2);
        // SAFETY: `wire` is alive for the view's use.
        let view = unsafe { Context::from_raw(&raw) };
        assert_eq!(view.seed(), 99);
        assert!(view.has_scene());
        assert_eq!(view.robot_conf(), None);
        assert_eq!(view.target(), Some("soup-can"));
        let names: Vec<&str> = view.objects().map(|o| o.name).collect();
        assert_eq!(names, ["soup-can", "cereal"]);
        let can = view.object("soup-can").unwrap();
        assert_eq!(
            can.shape,
            Some(imagine_tamp_plugin_sdk::Shape::Cylinder {
                radius: 0.033,
                half_height: 0.05
            })
        );
        assert_eq!(can.pose.position, [0.6, 0.1, 0.55]);
        let region = view.region("tier1").unwrap();
        assert_eq!(region.surface, "shelf.tier1");
        assert!(region.contains([0.7, 0.3, 0.6]));
        let fluent = view.fluents().next().unwrap();
        assert_eq!(fluent.predicate, "at-pose");
        assert_eq!(
            fluent.args().unwrap(),
            vec![
                imagine_tamp_plugin_sdk::Value::Symbol("cereal".into()),
                imagine_tamp_plugin_sdk::Value::Number(1.0)
            ]
        );
    }

    #[test]
    fn a_symbolic_context_is_empty() {
        let params = StreamParams::default();
        let wire = WireContext::new(&StreamContext::symbolic(&params, 5));
        assert_eq!(wire.raw().flags, 0);
        assert_eq!(wire.raw().objects_len, 0);
        assert_eq!(wire.raw().seed, 5);
    }
}
