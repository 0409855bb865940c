//! The space no camera has seen yet: a voxel grid over each support surface, carved free along
//! every pixel ray up to the depth it measured.
//!
//! "Unobserved space is never assumed free": motion and collision checks can add
//! [`UnknownSpace::unknown_boxes`] as obstacles, and visibility reasoning can ask
//! [`UnknownSpace::is_unknown`]. Each grid spans its surface's rectangle and rises
//! [`UnknownSpaceConfig::height`] above it (or to the board above, when that is lower). A cell
//! counts as observed once a ray has crossed it entirely, or has travelled at least half a cell
//! inside it before meeting a surface; cells that only hold the first few millimetres behind a
//! seen surface stay unknown. Observations accumulate: a cell once seen stays seen (objects the
//! robot later puts there are in the imagined scene, not here).

use std::collections::HashMap;

use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};

use crate::exec::{DepthImage, Observation};
use crate::geometry::collision::signed_distance_local;
use crate::geometry::{Aabb, Pose, Scene, Shape, SupportSurface};
use crate::render::Camera;

use super::error::ImagineError;

/// Most cells one surface's grid may hold (keeps memory bounded for user settings).
pub const MAX_CELLS_PER_SURFACE: u64 = 8_000_000;

/// Resolution and height of the unknown-space grids.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnknownSpaceConfig {
    /// Side of a cell in metres (default 2 cm).
    pub resolution: f64,
    /// How far above each surface the grid reaches, in metres (default 0.25 m), capped by the
    /// surface's clearance (the board above it).
    pub height: f64,
}

impl Default for UnknownSpaceConfig {
    fn default() -> Self {
        Self {
            resolution: 0.02,
            height: 0.25,
        }
    }
}

impl UnknownSpaceConfig {
    /// Checks that both values are positive and finite.
    pub fn validate(&self) -> Result<(), ImagineError> {
        for (key, value) in [
            ("imagination.unknown-space.resolution", self.resolution),
            ("imagination.unknown-space.height", self.height),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(ImagineError::InvalidConfig {
                    key,
                    reason: format!("must be positive and finite, got {value}"),
                });
            }
        }
        Ok(())
    }
}

/// A box of unobserved cells, oriented with its support surface.
#[derive(Clone, Debug, PartialEq)]
pub struct UnknownBox {
    /// The support surface whose grid it belongs to.
    pub surface: String,
    /// World pose of the box's centre (axes along the surface's).
    pub pose: Pose,
    /// Half side lengths along the box's local axes.
    pub half_extents: Vector3<f64>,
}

impl UnknownBox {
    /// The box as a shape (to be placed at [`Self::pose`]).
    pub fn shape(&self) -> Shape {
        Shape::Box {
            half_extents: self.half_extents,
        }
    }

    /// World axis-aligned box around it (exact when the surface is axis-aligned in yaw).
    pub fn aabb(&self) -> Aabb {
        self.shape().aabb(&self.pose)
    }

    /// Whether `point` lies inside it.
    pub fn contains(&self, point: &Point3<f64>) -> bool {
        let local = self.pose.inverse_transform_point(point);
        (0..3).all(|i| local[i].abs() <= self.half_extents[i])
    }
}

/// Which cells of the grids over the support surfaces no camera ray has passed through yet.
#[derive(Clone, Debug, PartialEq)]
pub struct UnknownSpace {
    config: UnknownSpaceConfig,
    grids: Vec<SurfaceGrid>,
}

/// One surface's grid, in the surface's frame: cell `(i, j, k)` spans
/// `lo + (i, j, k) ⊙ cell .. lo + (i + 1, j + 1, k + 1) ⊙ cell`.
#[derive(Clone, Debug, PartialEq)]
struct SurfaceGrid {
    surface: String,
    frame: Pose,
    lo: Vector3<f64>,
    cell: Vector3<f64>,
    dims: [usize; 3],
    observed: Vec<bool>,
}

impl UnknownSpace {
    /// Everything unknown over each of `surfaces`.
    pub fn new(
        surfaces: &[SupportSurface],
        config: UnknownSpaceConfig,
    ) -> Result<Self, ImagineError> {
        config.validate()?;
        let grids = surfaces
            .iter()
            .map(|s| SurfaceGrid::new(s, &config))
            .collect::<Result<_, _>>()?;
        Ok(Self { config, grids })
    }

    /// Everything unknown over every support surface of `scene`.
    pub fn for_scene(scene: &Scene, config: UnknownSpaceConfig) -> Result<Self, ImagineError> {
        Self::new(&scene.surfaces(), config)
    }

    /// The settings.
    pub fn config(&self) -> &UnknownSpaceConfig {
        &self.config
    }

    /// Names of the surfaces covered, in grid order.
    pub fn surfaces(&self) -> impl Iterator<Item = &str> + '_ {
        self.grids.iter().map(|g| g.surface.as_str())
    }

    /// Carves the cells `observation`'s pixel rays passed through. Returns how many cells
    /// became observed.
    pub fn integrate_observation(
        &mut self,
        observation: &Observation,
    ) -> Result<usize, ImagineError> {
        self.integrate(&observation.camera, &observation.depth)
    }

    /// Carves the cells each pixel ray of `camera` passed through before meeting the surface
    /// at its z-depth (background pixels: up to the far distance; unmeasured pixels carve
    /// nothing). Returns how many cells became observed.
    pub fn integrate(
        &mut self,
        camera: &Camera,
        depth: &DepthImage,
    ) -> Result<usize, ImagineError> {
        if depth.width() != camera.width() || depth.height() != camera.height() {
            return Err(ImagineError::ImageSizeMismatch {
                image: "depth",
                got_width: depth.width(),
                got_height: depth.height(),
                width: camera.width(),
                height: camera.height(),
            });
        }
        let mut carved = 0;
        let width = depth.width() as usize;
        for (index, &z) in depth.as_slice().iter().enumerate() {
            let end = if z.is_nan() {
                continue;
            } else if z.is_infinite() {
                camera.far()
            } else {
                f64::from(z)
            };
            let (u, v) = ((index % width) as u32, (index / width) as u32);
            let (origin, direction) = camera.pixel_ray(u, v);
            for grid in &mut self.grids {
                carved += grid.carve(&origin, &direction, camera.near(), end);
            }
        }
        Ok(carved)
    }

    /// Whether `point` lies in a grid cell no ray has passed through. Points outside every
    /// grid are not modelled and report `false` (see [`Self::covers`]).
    pub fn is_unknown(&self, point: &Point3<f64>) -> bool {
        self.grids
            .iter()
            .any(|g| g.cell_of(point).is_some_and(|c| !g.observed_at(c)))
    }

    /// Whether `point` lies inside one of the grids.
    pub fn covers(&self, point: &Point3<f64>) -> bool {
        self.grids.iter().any(|g| g.cell_of(point).is_some())
    }

    /// Cells in all grids.
    pub fn cell_count(&self) -> usize {
        self.grids.iter().map(|g| g.observed.len()).sum()
    }

    /// Cells no ray has passed through.
    pub fn unknown_cell_count(&self) -> usize {
        self.grids
            .iter()
            .map(|g| g.observed.iter().filter(|o| !**o).count())
            .sum()
    }

    /// Volume of the unknown cells in m³.
    pub fn unknown_volume(&self) -> f64 {
        self.grids
            .iter()
            .map(|g| {
                g.cell.x * g.cell.y * g.cell.z * g.observed.iter().filter(|o| !**o).count() as f64
            })
            .sum()
    }

    /// The unknown cells merged into boxes (runs along x, then equal runs across y, then equal
    /// rectangles across z).
    pub fn unknown_boxes(&self) -> Vec<UnknownBox> {
        self.grids
            .iter()
            .flat_map(|g| g.boxes(&g.unknown_mask(), usize::MAX))
            .collect()
    }

    /// [`Self::unknown_boxes`] without the cells whose centre lies inside a movable object of
    /// `scene` (space the imagined geometry already accounts for).
    pub fn unknown_boxes_outside(&self, scene: &Scene) -> Vec<UnknownBox> {
        self.unknown_boxes_outside_at_most(scene, usize::MAX)
    }

    /// [`Self::unknown_boxes_outside`] with no box more than `max_cells` cells along any
    /// axis: a motion that must pass through some of the space can leave out just the boxes
    /// it reaches into.
    pub fn unknown_boxes_outside_at_most(
        &self,
        scene: &Scene,
        max_cells: usize,
    ) -> Vec<UnknownBox> {
        self.grids
            .iter()
            .flat_map(|g| {
                let mut mask = g.unknown_mask();
                g.clear_inside(&mut mask, scene);
                g.boxes(&mask, max_cells.max(1))
            })
            .collect()
    }

    /// World axis-aligned boxes of [`Self::unknown_boxes`].
    pub fn unknown_aabbs(&self) -> Vec<Aabb> {
        self.unknown_boxes().iter().map(UnknownBox::aabb).collect()
    }
}

impl SurfaceGrid {
    fn new(surface: &SupportSurface, config: &UnknownSpaceConfig) -> Result<Self, ImagineError> {
        let height = config.height.min(surface.clearance);
        let extent = Vector3::new(
            2.0 * surface.half_extents[0],
            2.0 * surface.half_extents[1],
            height,
        );
        if !extent.iter().all(|e| e.is_finite() && *e > 0.0) {
            return Err(ImagineError::InvalidConfig {
                key: "imagination.unknown-space",
                reason: format!(
                    "surface `{}` has no volume to grid ({:.3} x {:.3} x {:.3} m)",
                    surface.name, extent.x, extent.y, extent.z
                ),
            });
        }
        let counts = extent.map(|e| (e / config.resolution).ceil().max(1.0));
        let cells = counts.iter().product::<f64>();
        if cells > MAX_CELLS_PER_SURFACE as f64 {
            return Err(ImagineError::GridTooLarge {
                surface: surface.name.clone(),
                cells: cells.min(u64::MAX as f64) as u64,
                max: MAX_CELLS_PER_SURFACE,
            });
        }
        let dims = [counts.x as usize, counts.y as usize, counts.z as usize];
        Ok(Self {
            surface: surface.name.clone(),
            frame: surface.pose,
            lo: Vector3::new(-surface.half_extents[0], -surface.half_extents[1], 0.0),
            cell: extent.component_div(&counts),
            dims,
            observed: vec![false; dims[0] * dims[1] * dims[2]],
        })
    }

    fn index(&self, [i, j, k]: [usize; 3]) -> usize {
        (k * self.dims[1] + j) * self.dims[0] + i
    }

    fn observed_at(&self, cell: [usize; 3]) -> bool {
        self.observed.get(self.index(cell)).copied().unwrap_or(true)
    }

    /// The cell holding a world point, if the grid holds the point.
    fn cell_of(&self, point: &Point3<f64>) -> Option<[usize; 3]> {
        let local = self.frame.inverse_transform_point(point).coords - self.lo;
        let mut cell = [0; 3];
        for a in 0..3 {
            let f = local[a] / self.cell[a];
            if !(0.0..=self.dims[a] as f64).contains(&f) {
                return None;
            }
            cell[a] = (f as usize).min(self.dims[a] - 1);
        }
        Some(cell)
    }

    /// Marks the cells the ray `origin + t·direction`, `t ∈ [near, end]`, passed through;
    /// returns how many were newly marked (Amanatides–Woo traversal).
    fn carve(
        &mut self,
        origin: &Point3<f64>,
        direction: &Vector3<f64>,
        near: f64,
        end: f64,
    ) -> usize {
        let p = self.frame.inverse_transform_point(origin).coords - self.lo;
        let d = self.frame.rotation.inverse_transform_vector(direction);
        let speed = d.norm();
        if !(speed > 0.0 && end > near) {
            return 0;
        }
        let extent = self.cell.component_mul(&Vector3::new(
            self.dims[0] as f64,
            self.dims[1] as f64,
            self.dims[2] as f64,
        ));
        let (mut t_enter, mut t_exit) = (near, f64::INFINITY);
        for a in 0..3 {
            if d[a].abs() < 1e-15 {
                if p[a] < 0.0 || p[a] > extent[a] {
                    return 0;
                }
                continue;
            }
            let (t0, t1) = ((0.0 - p[a]) / d[a], (extent[a] - p[a]) / d[a]);
            t_enter = t_enter.max(t0.min(t1));
            t_exit = t_exit.min(t0.max(t1));
        }
        let stop = t_exit.min(end);
        if t_enter >= stop {
            return 0;
        }
        let start = p + d * t_enter;
        let mut cell = [0usize; 3];
        let mut step = [0isize; 3];
        let mut t_next = [f64::INFINITY; 3];
        let mut t_delta = [f64::INFINITY; 3];
        for a in 0..3 {
            let c = ((start[a] / self.cell[a]).floor().max(0.0) as usize).min(self.dims[a] - 1);
            cell[a] = c;
            if d[a] > 1e-15 {
                step[a] = 1;
                t_next[a] = t_enter + ((c + 1) as f64 * self.cell[a] - start[a]) / d[a];
                t_delta[a] = self.cell[a] / d[a];
            } else if d[a] < -1e-15 {
                step[a] = -1;
                t_next[a] = t_enter + (c as f64 * self.cell[a] - start[a]) / d[a];
                t_delta[a] = -self.cell[a] / d[a];
            }
        }
        // A ray that ends in a cell has seen its front part only; half a cell of travel inside
        // it is taken as having seen it.
        let half_cell = 0.5 * self.cell.min();
        let tolerance = 1e-9 * (1.0 + end.abs().min(1e6));
        let mut t_cell = t_enter;
        let mut carved = 0;
        loop {
            let (axis, t_leave) =
                (0..3)
                    .map(|a| (a, t_next[a]))
                    .fold(
                        (0, f64::INFINITY),
                        |best, x| if x.1 < best.1 { x } else { best },
                    );
            let seen = t_leave <= end + tolerance || (end - t_cell) * speed >= half_cell;
            if seen {
                let index = self.index(cell);
                if let Some(o) = self.observed.get_mut(index)
                    && !*o
                {
                    *o = true;
                    carved += 1;
                }
            }
            if t_leave >= stop {
                break;
            }
            let next = cell[axis] as isize + step[axis];
            if next < 0 || next >= self.dims[axis] as isize {
                break;
            }
            cell[axis] = next as usize;
            t_cell = t_leave;
            t_next[axis] += t_delta[axis];
        }
        carved
    }

    fn unknown_mask(&self) -> Vec<bool> {
        self.observed.iter().map(|o| !o).collect()
    }

    fn cell_center(&self, [i, j, k]: [usize; 3]) -> Point3<f64> {
        let local = self.lo
            + Vector3::new(
                (i as f64 + 0.5) * self.cell.x,
                (j as f64 + 0.5) * self.cell.y,
                (k as f64 + 0.5) * self.cell.z,
            );
        self.frame * Point3::from(local)
    }

    /// Clears the cells whose centre lies inside a movable object of `scene`.
    fn clear_inside(&self, mask: &mut [bool], scene: &Scene) {
        for object in scene.movable_objects() {
            let aabb = object.aabb();
            // The object's box in grid coordinates bounds the cells worth testing.
            let corners = (0..8).map(|c| {
                let p = Point3::new(
                    if c & 1 == 0 { aabb.mins.x } else { aabb.maxs.x },
                    if c & 2 == 0 { aabb.mins.y } else { aabb.maxs.y },
                    if c & 4 == 0 { aabb.mins.z } else { aabb.maxs.z },
                );
                self.frame.inverse_transform_point(&p).coords - self.lo
            });
            let (mut lo, mut hi) = ([usize::MAX; 3], [0usize; 3]);
            for corner in corners {
                for a in 0..3 {
                    let f = (corner[a] / self.cell[a]).floor();
                    let c = f.clamp(0.0, (self.dims[a] - 1) as f64) as usize;
                    lo[a] = lo[a].min(c);
                    hi[a] = hi[a].max(c);
                }
            }
            if lo.iter().zip(&hi).any(|(l, h)| l > h) {
                continue;
            }
            for k in lo[2]..=hi[2] {
                for j in lo[1]..=hi[1] {
                    for i in lo[0]..=hi[0] {
                        let centre = self.cell_center([i, j, k]);
                        let local = object.pose().inverse_transform_point(&centre);
                        if signed_distance_local(object.shape(), &local).0 < 0.0 {
                            let index = self.index([i, j, k]);
                            if let Some(m) = mask.get_mut(index) {
                                *m = false;
                            }
                        }
                    }
                }
            }
        }
    }

    /// The set cells of `mask` merged into boxes.
    fn boxes(&self, mask: &[bool], max_cells: usize) -> Vec<UnknownBox> {
        let [nx, ny, nz] = self.dims;
        // Open boxes keyed by their (i0, i1, j0, j1) footprint, with their z range.
        let mut open: HashMap<(usize, usize, usize, usize), (usize, usize)> = HashMap::new();
        let mut done = Vec::new();
        for k in 0..nz {
            // Rectangles of this layer keyed by their x run, with their y range.
            let mut rects: HashMap<(usize, usize), (usize, usize)> = HashMap::new();
            let mut layer = Vec::new();
            for j in 0..ny {
                let mut i = 0;
                while i < nx {
                    if !mask.get(self.index([i, j, k])).copied().unwrap_or(false) {
                        i += 1;
                        continue;
                    }
                    let i0 = i;
                    while i < nx && mask.get(self.index([i, j, k])).copied().unwrap_or(false) {
                        i += 1;
                    }
                    let key = (i0, i);
                    match rects.get_mut(&key) {
                        Some((_, j1)) if *j1 == j => *j1 = j + 1,
                        _ => {
                            if let Some((j0, j1)) = rects.insert(key, (j, j + 1)) {
                                layer.push((i0, i, j0, j1));
                            }
                        }
                    }
                }
            }
            layer.extend(
                rects
                    .into_iter()
                    .map(|((i0, i1), (j0, j1))| (i0, i1, j0, j1)),
            );
            let mut next_open = HashMap::new();
            for footprint in layer {
                let z = match open.remove(&footprint) {
                    Some((k0, k1)) if k1 == k => (k0, k + 1),
                    Some(finished) => {
                        done.push((footprint, finished));
                        (k, k + 1)
                    }
                    None => (k, k + 1),
                };
                next_open.insert(footprint, z);
            }
            done.extend(open.drain());
            open = next_open;
        }
        done.extend(open);
        // No side longer than `max_cells`.
        let chunks = |a: usize, b: usize| {
            (a..b)
                .step_by(max_cells)
                .map(move |s| (s, s.saturating_add(max_cells).min(b)))
        };
        let mut done: Vec<(Footprint, (usize, usize))> = done
            .into_iter()
            .flat_map(|((i0, i1, j0, j1), (k0, k1))| {
                chunks(i0, i1).flat_map(move |(a0, a1)| {
                    chunks(j0, j1).flat_map(move |(b0, b1)| {
                        chunks(k0, k1).map(move |(c0, c1)| ((a0, a1, b0, b1), (c0, c1)))
                    })
                })
            })
            .collect();
        // A stable order regardless of hash iteration.
        done.sort_unstable_by_key(|&((i0, i1, j0, j1), (k0, k1))| (k0, j0, i0, k1, j1, i1));
        done.into_iter()
            .map(|((i0, i1, j0, j1), (k0, k1))| {
                let lo = self.lo
                    + Vector3::new(
                        i0 as f64 * self.cell.x,
                        j0 as f64 * self.cell.y,
                        k0 as f64 * self.cell.z,
                    );
                let hi = self.lo
                    + Vector3::new(
                        i1 as f64 * self.cell.x,
                        j1 as f64 * self.cell.y,
                        k1 as f64 * self.cell.z,
                    );
                let centre = (lo + hi) * 0.5;
                UnknownBox {
                    surface: self.surface.clone(),
                    pose: self.frame
                        * Pose::from_parts(Translation3::from(centre), UnitQuaternion::identity()),
                    half_extents: (hi - lo) * 0.5,
                }
            })
            .collect()
    }
}

/// A box's cell range in x and y: `(i0, i1, j0, j1)`, ends excluded.
type Footprint = (usize, usize, usize, usize);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose::pose_from_translation;
    use crate::geometry::{SceneObject, Shape};
    use crate::render::PreparedScene;

    /// A 0.4 m × 0.4 m surface at z = 0 centred on the origin, gridded 0.2 m high.
    fn surface() -> SupportSurface {
        SupportSurface {
            name: "table.top".into(),
            pose: Pose::identity(),
            half_extents: [0.2, 0.2],
            clearance: f64::INFINITY,
        }
    }

    fn config() -> UnknownSpaceConfig {
        UnknownSpaceConfig {
            resolution: 0.02,
            height: 0.2,
        }
    }

    /// A wall standing across the surface at x = 0 (4 cm thick, 0.3 m tall), seen from
    /// x = +0.6 m at mid-height.
    fn wall_scene_and_camera() -> (Scene, Camera) {
        let mut scene = Scene::new("wall");
        scene
            .insert(SceneObject::new(
                "wall",
                Shape::cuboid(0.04, 0.6, 0.3),
                pose_from_translation(0.0, 0.0, 0.15),
            ))
            .unwrap();
        let camera = Camera::look_at(
            &Point3::new(0.6, 0.0, 0.1),
            &Point3::new(0.0, 0.0, 0.1),
            &Vector3::z(),
            96,
            96,
        )
        .unwrap()
        .with_vertical_fov_degrees(70.0)
        .unwrap();
        (scene, camera)
    }

    #[test]
    fn space_behind_a_wall_stays_unknown_and_space_in_front_is_seen() {
        let (scene, camera) = wall_scene_and_camera();
        let segmentation = PreparedScene::new(&scene).unwrap().segment(&camera);
        let depth = DepthImage::from_segmentation(&segmentation);
        let mut space = UnknownSpace::new(&[surface()], config()).unwrap();
        let before = space.unknown_cell_count();
        assert_eq!(before, space.cell_count());
        let carved = space.integrate(&camera, &depth).unwrap();
        assert!(carved > 0);
        assert_eq!(space.unknown_cell_count(), before - carved);
        for z in [0.03, 0.1, 0.17] {
            for y in [-0.15, 0.0, 0.15] {
                assert!(
                    !space.is_unknown(&Point3::new(0.1, y, z)),
                    "in front at y={y} z={z}"
                );
                assert!(!space.is_unknown(&Point3::new(0.17, y, z)));
                assert!(
                    space.is_unknown(&Point3::new(-0.05, y, z)),
                    "behind at y={y} z={z}"
                );
                assert!(space.is_unknown(&Point3::new(-0.17, y, z)));
            }
        }
        // Outside the grid nothing is modelled.
        assert!(!space.covers(&Point3::new(0.5, 0.0, 0.1)));
        assert!(!space.is_unknown(&Point3::new(0.5, 0.0, 0.1)));
        // Integrating the same view again changes nothing.
        assert_eq!(space.integrate(&camera, &depth).unwrap(), 0);
    }

    #[test]
    fn merged_boxes_cover_exactly_the_unknown_cells() {
        let (scene, camera) = wall_scene_and_camera();
        let segmentation = PreparedScene::new(&scene).unwrap().segment(&camera);
        let mut space = UnknownSpace::new(&[surface()], config()).unwrap();
        space
            .integrate(&camera, &DepthImage::from_segmentation(&segmentation))
            .unwrap();
        let boxes = space.unknown_boxes();
        assert!(
            boxes.len() < space.unknown_cell_count() / 4,
            "{} boxes",
            boxes.len()
        );
        let volume: f64 = boxes.iter().map(|b| 8.0 * b.half_extents.product()).sum();
        assert!((volume - space.unknown_volume()).abs() < 1e-9);
        // Every cell centre is unknown exactly when some box holds it.
        let grid = &space.grids[0];
        for k in 0..grid.dims[2] {
            for j in 0..grid.dims[1] {
                for i in 0..grid.dims[0] {
                    let c = grid.cell_center([i, j, k]);
                    let in_box = boxes.iter().filter(|b| b.contains(&c)).count();
                    assert_eq!(in_box == 1, space.is_unknown(&c), "cell {i} {j} {k}");
                }
            }
        }
        // The wall itself accounts for the cells inside it.
        let outside = space.unknown_boxes_outside(&scene);
        let outside_volume: f64 = outside.iter().map(|b| 8.0 * b.half_extents.product()).sum();
        assert!(outside_volume < volume);
        assert!(
            outside
                .iter()
                .all(|b| !b.contains(&Point3::new(0.0, 0.0, 0.1)))
        );
    }

    #[test]
    fn capped_boxes_cover_the_same_cells_with_no_long_side() {
        let (scene, camera) = wall_scene_and_camera();
        let segmentation = PreparedScene::new(&scene).unwrap().segment(&camera);
        let mut space = UnknownSpace::new(&[surface()], config()).unwrap();
        space
            .integrate(&camera, &DepthImage::from_segmentation(&segmentation))
            .unwrap();
        let volume = |boxes: &[UnknownBox]| -> f64 {
            boxes.iter().map(|b| 8.0 * b.half_extents.product()).sum()
        };
        let whole = space.unknown_boxes_outside(&scene);
        let capped = space.unknown_boxes_outside_at_most(&scene, 3);
        assert!(capped.len() > whole.len());
        assert!((volume(&capped) - volume(&whole)).abs() < 1e-9);
        let cell = config().resolution;
        for b in &capped {
            assert!(
                b.half_extents.iter().all(|h| 2.0 * h <= 3.0 * cell + 1e-9),
                "{:?}",
                b.half_extents
            );
        }
        let grid = &space.grids[0];
        for k in 0..grid.dims[2] {
            for j in 0..grid.dims[1] {
                for i in 0..grid.dims[0] {
                    let c = grid.cell_center([i, j, k]);
                    let held =
                        |boxes: &[UnknownBox]| boxes.iter().filter(|b| b.contains(&c)).count();
                    assert_eq!(held(&capped), held(&whole), "cell {i} {j} {k}");
                }
            }
        }
    }

    #[test]
    fn background_rays_carve_through_and_unmeasured_pixels_do_not() {
        let camera = Camera::look_at(
            &Point3::new(0.0, 0.0, 0.6),
            &Point3::origin(),
            &Vector3::x(),
            32,
            32,
        )
        .unwrap()
        .with_far(5.0)
        .unwrap();
        let mut space = UnknownSpace::new(&[surface()], config()).unwrap();
        let unmeasured = DepthImage::from_raw(32, 32, vec![f32::NAN; 32 * 32]).unwrap();
        assert_eq!(space.integrate(&camera, &unmeasured).unwrap(), 0);
        let empty = DepthImage::from_raw(32, 32, vec![f32::INFINITY; 32 * 32]).unwrap();
        space.integrate(&camera, &empty).unwrap();
        assert!(!space.is_unknown(&Point3::new(0.0, 0.0, 0.01)));
        assert!(!space.is_unknown(&Point3::new(0.15, -0.15, 0.19)));
        let wrong = DepthImage::from_raw(8, 8, vec![1.0; 64]).unwrap();
        assert!(space.integrate(&camera, &wrong).is_err());
    }

    #[test]
    fn rejects_bad_settings() {
        let bad = UnknownSpaceConfig {
            resolution: 0.0,
            height: 0.2,
        };
        assert!(UnknownSpace::new(&[surface()], bad).is_err());
        let tiny = UnknownSpaceConfig {
            resolution: 1e-5,
            height: 0.2,
        };
        assert!(matches!(
            UnknownSpace::new(&[surface()], tiny),
            Err(ImagineError::GridTooLarge { .. })
        ));
    }
}
