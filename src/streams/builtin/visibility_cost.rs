//! `visibility-cost` (bound to the domain's `view-cost`): the paper's viewpoint score c_view.
//!
//! For object `o` hypothesised at pose `p` and viewpoint `v`:
//! c_view(v) = (λ_vis c_vis(v) + λ_effort c̄_effort(v)) / (λ_vis + λ_effort), with
//! c_vis(v) = exp(−n_vis(v) / σ_pix) from the number of pixels showing `o` in a
//! `render_size`² (64 × 64) segmentation of the context's scene with `o` moved to `p`, and
//! c̄_effort(v) = ‖p_current − p_v‖ / d_max, where p_current is the arm's camera position
//! at the current configuration (forward kinematics of the tool link and the camera mount)
//! and p_v the viewpoint's eye. The formulas are [`crate::evaluate::cost_terms`]'s.

use super::inputs;
use super::view_scoring::{camera_position, score_viewpoints, view_params, with_target_at};
use crate::streams::context::StreamContext;
use crate::streams::error::StreamError;
use crate::streams::kind::{StreamArity, StreamKind};
use crate::streams::output::StreamOutput;
use crate::streams::stream::{Stream, StreamInstance};
use crate::streams::value::Value;

/// The built-in's name.
pub const NAME: &str = "visibility-cost";

/// c_view of a viewpoint on an object at a pose.
#[derive(Debug, Clone, Copy, Default)]
pub struct VisibilityCost;

impl VisibilityCost {
    /// c_view for inputs `(object, pose, viewpoint)`.
    pub fn evaluate(&self, inputs: &[Value], ctx: &StreamContext<'_>) -> Result<f64, StreamError> {
        let scene = inputs::scene(NAME, ctx)?;
        let robot = inputs::robot(NAME, ctx)?;
        let object = inputs::scene_object(NAME, scene, inputs, 0)?;
        let pose = inputs::pose(NAME, inputs, 1)?;
        let viewpoint = inputs::viewpoint(NAME, inputs, 2)?;
        let params = view_params(NAME, ctx.params)?;
        let hypothesis = with_target_at(NAME, scene, object, pose)?;
        let p_current = camera_position(NAME, robot, &robot.conf)?;
        let terms = score_viewpoints(
            NAME,
            &hypothesis,
            std::slice::from_ref(&viewpoint.viewpoint),
            ctx.params.render_size,
            &p_current,
            &params,
        )?;
        terms
            .first()
            .map(|t| t.c_view)
            .ok_or_else(|| StreamError::failed(NAME, "the viewpoint was not rendered"))
    }
}

struct CostInstance<'s> {
    stream: &'s VisibilityCost,
    inputs: Option<Vec<Value>>,
}

impl StreamInstance for CostInstance<'_> {
    fn next(&mut self, ctx: &StreamContext<'_>) -> Result<Option<StreamOutput>, StreamError> {
        match self.inputs.take() {
            Some(inputs) => Ok(Some(StreamOutput::cost(
                self.stream.evaluate(&inputs, ctx)?,
            ))),
            None => Ok(None),
        }
    }
}

impl Stream for VisibilityCost {
    fn name(&self) -> &str {
        NAME
    }

    fn kind(&self) -> StreamKind {
        StreamKind::Cost
    }

    fn arity(&self) -> StreamArity {
        StreamArity::new(3, 0)
    }

    fn description(&self) -> &str {
        "c_view: visibility (64x64 target pixels) and reach effort of a viewpoint"
    }

    fn instantiate<'s>(
        &'s self,
        inputs: &[Value],
        _ctx: &StreamContext<'_>,
    ) -> Result<Box<dyn StreamInstance + 's>, StreamError> {
        Ok(Box::new(CostInstance {
            stream: self,
            inputs: Some(inputs.to_vec()),
        }))
    }

    /// Tuples on the same object and pose share one scene hypothesis and one batch render
    /// of all their viewpoints; each result equals that of a call with the tuple alone.
    fn evaluate_batch(
        &self,
        inputs: &[Vec<Value>],
        ctx: &StreamContext<'_>,
        max_outputs: usize,
    ) -> Vec<Result<Vec<StreamOutput>, StreamError>> {
        if max_outputs == 0 {
            return inputs.iter().map(|_| Ok(Vec::new())).collect();
        }
        match self.evaluate_grouped(inputs, ctx) {
            Ok(costs) => costs
                .into_iter()
                .map(|c| c.map(|c| vec![StreamOutput::cost(c)]))
                .collect(),
            Err(e) => inputs.iter().map(|_| Err(e.clone())).collect(),
        }
    }
}

impl VisibilityCost {
    /// c_view of every tuple, grouping tuples by (object, pose); the outer error is a
    /// context problem shared by all tuples.
    fn evaluate_grouped(
        &self,
        inputs: &[Vec<Value>],
        ctx: &StreamContext<'_>,
    ) -> Result<Vec<Result<f64, StreamError>>, StreamError> {
        let scene = inputs::scene(NAME, ctx)?;
        let robot = inputs::robot(NAME, ctx)?;
        let params = view_params(NAME, ctx.params)?;
        let p_current = camera_position(NAME, robot, &robot.conf)?;
        let mut results: Vec<Result<f64, StreamError>> = inputs
            .iter()
            .map(|_| Err(StreamError::failed(NAME, "not evaluated")))
            .collect();
        // Groups in order of first appearance, so the work is the same on every run.
        let mut groups: Vec<(PoseKey, Vec<usize>)> = Vec::new();
        for (i, tuple) in inputs.iter().enumerate() {
            let parsed = inputs::scene_object(NAME, scene, tuple, 0).and_then(|o| {
                let pose = inputs::pose(NAME, tuple, 1)?;
                inputs::viewpoint(NAME, tuple, 2)?;
                Ok(PoseKey::new(o.name(), pose))
            });
            match parsed {
                Ok(key) => match groups.iter_mut().find(|(k, _)| *k == key) {
                    Some((_, members)) => members.push(i),
                    None => groups.push((key, vec![i])),
                },
                Err(e) => {
                    if let Some(slot) = results.get_mut(i) {
                        *slot = Err(e);
                    }
                }
            }
        }
        for (_, members) in groups {
            let Some(first) = members.first().and_then(|&i| inputs.get(i)) else {
                continue;
            };
            let group = inputs::scene_object(NAME, scene, first, 0)
                .and_then(|o| with_target_at(NAME, scene, o, inputs::pose(NAME, first, 1)?))
                .and_then(|hypothesis| {
                    let viewpoints = members
                        .iter()
                        .filter_map(|&i| inputs.get(i))
                        .map(|t| inputs::viewpoint(NAME, t, 2).map(|v| v.viewpoint.clone()))
                        .collect::<Result<Vec<_>, _>>()?;
                    score_viewpoints(
                        NAME,
                        &hypothesis,
                        &viewpoints,
                        ctx.params.render_size,
                        &p_current,
                        &params,
                    )
                });
            match group {
                Ok(terms) => {
                    for (&i, t) in members.iter().zip(terms) {
                        if let Some(slot) = results.get_mut(i) {
                            *slot = Ok(t.c_view);
                        }
                    }
                }
                Err(e) => {
                    for &i in &members {
                        if let Some(slot) = results.get_mut(i) {
                            *slot = Err(e.clone());
                        }
                    }
                }
            }
        }
        Ok(results)
    }
}

/// An object name and the exact bits of a pose, to group batch tuples.
#[derive(Debug, Clone, PartialEq, Eq)]
struct PoseKey {
    object: String,
    bits: [u64; 7],
}

impl PoseKey {
    fn new(object: &str, pose: &crate::geometry::Pose) -> Self {
        let t = pose.translation.vector;
        let q = pose.rotation.coords;
        PoseKey {
            object: object.to_string(),
            bits: [t.x, t.y, t.z, q.x, q.y, q.z, q.w].map(f64::to_bits),
        }
    }
}
