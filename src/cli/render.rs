//! `imagine-tamp render`: render a scene file to a PNG (shaded view or segmentation).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, bail};
use clap::Args;
use nalgebra::{Point3, Vector3};

use imagine_tamp::geometry::{FixtureKind, Scene};
use imagine_tamp::render::viewpoints::{
    ViewpointLayout, ViewpointOptions, scene_viewpoints, target_point,
};
use imagine_tamp::render::{
    PreparedScene, RenderFilter, Viewpoint, segmentation_image, shaded_image,
};

/// Arguments of `render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Scene file (TOML).
    scene: PathBuf,
    /// Camera position `x,y,z` in metres (needs --look-at).
    #[arg(long, value_parser = parse_point, allow_hyphen_values = true, requires = "look_at", conflicts_with = "view")]
    camera: Option<Point3<f64>>,
    /// Point the camera looks at, `x,y,z` in metres (needs --camera).
    #[arg(long, value_parser = parse_point, allow_hyphen_values = true, requires = "camera")]
    look_at: Option<Point3<f64>>,
    /// Use the N-th (0-based) candidate viewpoint of the scene's target: the frontal grid for
    /// a target on a shelf tier, the hemisphere otherwise.
    #[arg(long, value_name = "N")]
    view: Option<usize>,
    /// Width and height in pixels (default: the scene's camera settings).
    #[arg(long, value_name = "PIXELS")]
    size: Option<u32>,
    /// Width in pixels (overrides --size).
    #[arg(long)]
    width: Option<u32>,
    /// Height in pixels (overrides --size).
    #[arg(long)]
    height: Option<u32>,
    /// Vertical field of view in degrees (default: the scene's camera settings).
    #[arg(long, value_name = "DEG")]
    fov: Option<f64>,
    /// Leave the scene's target out of the image.
    #[arg(long)]
    hide_target: bool,
    /// Write the segmentation (one distinct colour per object) instead of the shaded view.
    #[arg(long)]
    segmentation: bool,
    /// Output PNG file.
    #[arg(long, value_name = "FILE.png")]
    out: PathBuf,
}

fn parse_point(text: &str) -> Result<Point3<f64>, String> {
    let values: Vec<f64> = text
        .split(',')
        .map(|part| part.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("`{text}` is not x,y,z: {e}"))?;
    match values.as_slice() {
        [x, y, z] if values.iter().all(|v| v.is_finite()) => Ok(Point3::new(*x, *y, *z)),
        [_, _, _] => Err(format!("`{text}` has a non-finite coordinate")),
        _ => Err(format!(
            "`{text}` must be three comma-separated numbers x,y,z"
        )),
    }
}

/// Runs `render`.
pub fn run(args: RenderArgs) -> anyhow::Result<ExitCode> {
    let scene = Scene::load(&args.scene)
        .with_context(|| format!("cannot load scene `{}`", args.scene.display()))?;
    let settings = *scene.camera();
    let width = args.width.or(args.size).unwrap_or(settings.width);
    let height = args.height.or(args.size).unwrap_or(settings.height);
    let fov = args.fov.unwrap_or(settings.fov_deg);

    let (eye, look_at, description) = match (args.camera, args.look_at, args.view) {
        (Some(eye), Some(look_at), _) => (eye, look_at, "given camera".to_owned()),
        (_, _, Some(index)) => {
            let aim = target_point(&scene)
                .context("--view needs a scene with a target to aim the viewpoints at")?;
            let (layout, views) = scene_viewpoints(&scene, &aim, &ViewpointOptions::default())?;
            let Some(view) = views.get(index) else {
                bail!(
                    "--view {index} is out of range: the scene has {} viewpoints (0..={})",
                    views.len(),
                    views.len().saturating_sub(1)
                );
            };
            let layout = match layout {
                ViewpointLayout::FrontalGrid { tier } => format!("frontal grid at {tier}"),
                ViewpointLayout::Hemisphere => "hemisphere".to_owned(),
            };
            (
                view.eye,
                view.look_at,
                format!("viewpoint {index} of the {layout}"),
            )
        }
        _ => {
            let (eye, look_at) = default_camera(&scene, fov)?;
            (eye, look_at, "default camera".to_owned())
        }
    };

    // Straight up or down the image's up falls back to world x.
    let mut camera = Viewpoint::aimed(eye, look_at, &Vector3::z(), &Vector3::x())?
        .camera(width, height)?
        .with_vertical_fov_degrees(fov)?;
    if settings.far > settings.near {
        camera = camera.with_near(settings.near)?.with_far(settings.far)?;
    }
    let filter = RenderFilter::all().hide_target(args.hide_target);
    let prepared = PreparedScene::with_filter(&scene, &filter)?;
    let segmentation = prepared.segment(&camera);
    let image = if args.segmentation {
        segmentation_image(&segmentation)
    } else {
        shaded_image(&prepared, &camera, &segmentation)
    };
    image.write_png(&args.out)?;

    println!(
        "rendered {} ({description}: eye {:.3},{:.3},{:.3} looking at {:.3},{:.3},{:.3}) at {width}x{height} to {}",
        args.scene.display(),
        eye.x,
        eye.y,
        eye.z,
        look_at.x,
        look_at.y,
        look_at.z,
        args.out.display()
    );
    if let Some(target) = scene.target() {
        println!(
            "target `{}`: {} visible pixels{}",
            target.name(),
            segmentation.count(target.id()),
            if args.hide_target { " (hidden)" } else { "" }
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// A camera in front of the scene looking at the centre of its bounding box, far enough back
/// for the box's bounding sphere to fit the vertical field of view. "In front" is out of the
/// shelf's open side when there is a shelf, else the side the robot stands on.
fn default_camera(scene: &Scene, fov_deg: f64) -> anyhow::Result<(Point3<f64>, Point3<f64>)> {
    let Some(bounds) = scene.aabb() else {
        bail!("the scene has no objects to look at");
    };
    let centre = bounds.center();
    let radius = bounds.half_extents().norm().max(0.05);
    let shelf_front = scene.fixtures().iter().find_map(|f| match f.kind {
        FixtureKind::Shelf(_) => Some(f.pose.rotation * Vector3::x()),
        FixtureKind::Table(_) => None,
    });
    let robot_side = {
        let to_robot = scene.robot_base().translation.vector - centre.coords;
        Vector3::new(to_robot.x, to_robot.y, 0.0).try_normalize(1e-6)
    };
    let front = shelf_front.or(robot_side).unwrap_or_else(Vector3::x);
    let horizontal = Vector3::new(front.x, front.y, 0.0)
        .try_normalize(1e-6)
        .unwrap_or_else(Vector3::x);
    // Slightly from above, as a person standing in front would see it.
    let elevation = 20f64.to_radians();
    let direction = horizontal * elevation.cos() + Vector3::z() * elevation.sin();
    let half_fov = (0.5 * fov_deg).to_radians().clamp(0.05, 1.5);
    let distance = 1.1 * radius / half_fov.sin();
    Ok((centre + direction * distance, centre))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_parse_and_bad_points_are_explained() {
        assert_eq!(
            parse_point("1,-2.5, 3").unwrap(),
            Point3::new(1.0, -2.5, 3.0)
        );
        assert!(parse_point("1,2").unwrap_err().contains("three"));
        assert!(parse_point("1,x,2").is_err());
        assert!(parse_point("1,inf,2").unwrap_err().contains("non-finite"));
    }
}
