//! The streams compiled into imagine-tamp, bound by name (`builtin:NAME`).
//!
//! Each built-in lives in its own file; [`CATALOG`] lists them with a factory so a stream
//! file's declaration of the same name binds to it without any config. The cost functions are
//! also listed under the names the object-search domain declares them by (`view-cost` for
//! `visibility-cost`, `effort` for `effort-cost`), so `streams/object-search.pddl` binds
//! completely with an empty binding table. `docs/builtin-streams.md` documents each one.

use std::sync::Arc;

use super::stream::Stream;

pub mod effort_cost;
pub mod gripper;
mod hand_check;
mod inputs;
pub mod inverse_kinematics;
pub mod plan_motion;
pub mod resting;
pub mod sample_grasp;
pub mod sample_placement;
pub mod sample_viewpoint;
mod seeding;
pub mod test_cfree;
mod view_scoring;
pub mod visibility_cost;

pub use effort_cost::EffortCost;
pub use gripper::ParallelGripper;
pub use inverse_kinematics::{GraspConfiguration, InverseKinematics};
pub use plan_motion::PlanMotion;
pub use resting::{SampleStacking, rests_on};
pub use sample_grasp::SampleGrasp;
pub use sample_placement::SamplePlacement;
pub use sample_viewpoint::{SampleViewpoint, ScoredViewpoint};
pub use test_cfree::{TestCfree, shapes_intersect};
pub use visibility_cost::VisibilityCost;

/// A built-in's name, one-line summary and factory.
pub struct BuiltinEntry {
    /// The name declarations bind to.
    pub name: &'static str,
    /// What it does.
    pub summary: &'static str,
    /// Makes an instance.
    pub create: fn() -> Arc<dyn Stream>,
}

fn visibility_cost() -> Arc<dyn Stream> {
    Arc::new(VisibilityCost)
}

fn effort_cost() -> Arc<dyn Stream> {
    Arc::new(EffortCost)
}

/// Every built-in stream.
pub const CATALOG: &[BuiltinEntry] = &[
    BuiltinEntry {
        name: sample_grasp::NAME,
        summary: "top and side grasps of a box or cylinder (Panda gripper), best first",
        create: || Arc::new(SampleGrasp::default()),
    },
    BuiltinEntry {
        name: sample_placement::NAME,
        summary: "stable, collision-free poses of an object inside a placement region",
        create: || Arc::new(SamplePlacement::default()),
    },
    BuiltinEntry {
        name: inverse_kinematics::NAME,
        summary: "collision-free IK for a grasp of an object at a pose, approach checked",
        create: || Arc::new(InverseKinematics::default()),
    },
    BuiltinEntry {
        name: sample_viewpoint::NAME,
        summary: "reachable viewpoints on a hypothesised target (frontal grid or hemisphere), \
                  best c_view first",
        create: || Arc::new(SampleViewpoint::default()),
    },
    BuiltinEntry {
        name: visibility_cost::NAME,
        summary: "c_view = (λ_vis c_vis + λ_effort c̄_effort) / (λ_vis + λ_effort) from a 64×64 \
                  target-pixel count",
        create: visibility_cost,
    },
    BuiltinEntry {
        name: "view-cost",
        summary: "the domain's name for visibility-cost",
        create: visibility_cost,
    },
    BuiltinEntry {
        name: effort_cost::NAME,
        summary: "d̄_opt: range-normalised RMS arm-joint displacement from the current \
                  configuration",
        create: effort_cost,
    },
    BuiltinEntry {
        name: "effort",
        summary: "the domain's name for effort-cost",
        create: effort_cost,
    },
    BuiltinEntry {
        name: test_cfree::NAME,
        summary: "whether two objects at two poses are free of each other",
        create: || Arc::new(TestCfree),
    },
    BuiltinEntry {
        name: resting::CONTAINED,
        summary: "whether an object at a pose rests inside a placement region",
        create: resting::test_contained,
    },
    BuiltinEntry {
        name: resting::SUPPORTED,
        summary: "whether an object at a pose rests on another object at its pose",
        create: resting::test_supported,
    },
    BuiltinEntry {
        name: resting::STACKING,
        summary: "upright, collision-free poses of an object resting on top of another",
        create: || Arc::new(SampleStacking),
    },
    BuiltinEntry {
        name: plan_motion::NAME,
        summary: "collision-free arm trajectory between two configurations, given at-pose and \
                  holding fluents",
        create: || Arc::new(PlanMotion::default()),
    },
];

/// Names of all built-ins, in catalog order.
pub fn names() -> Vec<&'static str> {
    CATALOG.iter().map(|e| e.name).collect()
}

/// Whether `name` is a built-in.
pub fn is_builtin(name: &str) -> bool {
    CATALOG.iter().any(|e| e.name == name)
}

/// A fresh instance of the built-in `name`.
pub fn create(name: &str) -> Option<Arc<dyn Stream>> {
    CATALOG
        .iter()
        .find(|e| e.name == name)
        .map(|e| (e.create)())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn catalog_names_are_unique_and_match_the_implementations() {
        let mut seen = names();
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(seen.len(), CATALOG.len());
        for entry in CATALOG {
            let stream = (entry.create)();
            let aliased = match entry.name {
                "view-cost" => visibility_cost::NAME,
                "effort" => effort_cost::NAME,
                name => name,
            };
            assert_eq!(stream.name(), aliased);
            assert!(!stream.description().is_empty());
        }
    }
}
