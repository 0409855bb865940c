//! `imagine-tamp robot URDF [--fk q1,...,qn] [--ik x,y,z,qx,qy,qz,qw --link NAME]`:
//! inspects a robot model, evaluates forward kinematics or solves inverse kinematics.
//!
//! `URDF` is a file path or the word `panda` (the shipped, embedded model). Without
//! `--fk`/`--ik` a summary is printed (links, joints, limits, DoF). Exit codes: 0 success,
//! 1 IK found no solution, 2 bad input (unreadable URDF, wrong joint count, bad numbers,
//! unknown link).

use std::path::PathBuf;
use std::process::ExitCode;

use imagine_tamp::robot::{
    IkConfig, IkError, IkMode, IkSolver, MeshPolicy, RobotModel, UrdfLoader, ik::AcceptAll,
    panda::PANDA_TCP_LINK,
};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::json;

use super::{EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK};

/// Prints a line, ignoring a closed stdout (e.g. piped into `head`) instead of panicking.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock(), $($arg)*);
    }};
}

/// Arguments of `robot`.
#[derive(Debug, clap::Args)]
pub struct RobotArgs {
    /// URDF file, or `panda` for the shipped Franka Emika Panda.
    urdf: String,
    /// Joint values (active joints in chain order, comma-separated): print every link's pose.
    #[arg(long, value_name = "Q1,...,QN", allow_hyphen_values = true)]
    fk: Option<String>,
    /// Target pose `x,y,z,qx,qy,qz,qw` (metres, unit quaternion) for `--link`: solve IK.
    #[arg(long, value_name = "X,Y,Z,QX,QY,QZ,QW", allow_hyphen_values = true)]
    ik: Option<String>,
    /// Link whose pose `--ik` targets (default: `panda_hand_tcp` when the robot has it).
    #[arg(long, value_name = "NAME")]
    link: Option<String>,
    /// Seed of the IK restarts.
    #[arg(long, default_value_t = 0, value_parser = super::parse_seed)]
    seed: u64,
    /// Match the target position only.
    #[arg(long)]
    position_only: bool,
    /// Extra directory for `package://` and relative mesh paths (repeatable).
    #[arg(long, value_name = "DIR")]
    package_root: Vec<PathBuf>,
    /// Replace missing collision meshes by bounding spheres (with a warning) instead of failing.
    #[arg(long)]
    mesh_fallback: bool,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// Runs `robot`.
pub fn run(args: RobotArgs) -> anyhow::Result<ExitCode> {
    match execute(&args) {
        Ok(code) => Ok(code),
        Err(message) => {
            eprintln!("error: {message}");
            Ok(ExitCode::from(EXIT_BAD_INPUT))
        }
    }
}

fn execute(args: &RobotArgs) -> Result<ExitCode, String> {
    let model = load(args)?;
    if args.fk.is_some() && args.ik.is_some() {
        return Err("give either --fk or --ik, not both".into());
    }
    if let Some(text) = &args.fk {
        let q = parse_numbers(text, "--fk")?;
        return forward(&model, &q, args.json);
    }
    if let Some(text) = &args.ik {
        return inverse(&model, text, args);
    }
    if args.link.is_some() {
        return Err("--link is only used with --ik".into());
    }
    summary(&model, args.json);
    Ok(ExitCode::from(EXIT_OK))
}

fn load(args: &RobotArgs) -> Result<RobotModel, String> {
    if args.urdf == "panda" {
        return RobotModel::try_panda().map_err(|e| e.to_string());
    }
    let mut loader = UrdfLoader::new().mesh_policy(if args.mesh_fallback {
        MeshPolicy::FallbackToPrimitive
    } else {
        MeshPolicy::Require
    });
    for root in &args.package_root {
        loader = loader.package_root(root.clone());
    }
    let loaded = loader.load_file(&args.urdf).map_err(|e| e.to_string())?;
    for warning in &loaded.warnings {
        eprintln!("warning: {warning}");
    }
    Ok(loaded.model)
}

fn parse_numbers(text: &str, option: &str) -> Result<Vec<f64>, String> {
    text.split(',')
        .map(|field| {
            let field = field.trim();
            field
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("{option}: `{field}` is not a finite number"))
        })
        .collect()
}

fn forward(model: &RobotModel, q: &[f64], json: bool) -> Result<ExitCode, String> {
    if q.len() != model.dof() {
        return Err(format!(
            "--fk: {} has {} joint values ({}), got {}",
            model.name(),
            model.dof(),
            model.active_joint_names().join(", "),
            q.len()
        ));
    }
    let poses = model.link_poses(q).map_err(|e| e.to_string())?;
    if json {
        let mut links = serde_json::Map::new();
        for (link, pose) in model.links().iter().zip(&poses) {
            links.insert(link.name.clone(), pose_json(pose));
        }
        say!("{}", json!({ "links": links }));
    } else {
        let width = model
            .links()
            .iter()
            .map(|l| l.name.len())
            .max()
            .unwrap_or(4)
            .max(4);
        say!(
            "{:<width$}  {:>9} {:>9} {:>9}   {:>8} {:>8} {:>8} {:>8}",
            "link",
            "x",
            "y",
            "z",
            "qx",
            "qy",
            "qz",
            "qw"
        );
        for (link, pose) in model.links().iter().zip(&poses) {
            let t = pose.translation.vector;
            let r = pose.rotation.coords;
            say!(
                "{:<width$}  {:>9.5} {:>9.5} {:>9.5}   {:>8.5} {:>8.5} {:>8.5} {:>8.5}",
                link.name,
                t.x,
                t.y,
                t.z,
                r.x,
                r.y,
                r.z,
                r.w
            );
        }
    }
    Ok(ExitCode::from(EXIT_OK))
}

fn pose_json(pose: &Isometry3<f64>) -> serde_json::Value {
    let t = pose.translation.vector;
    let r = pose.rotation.coords;
    json!({ "position": [t.x, t.y, t.z], "orientation": [r.x, r.y, r.z, r.w] })
}

fn inverse(model: &RobotModel, text: &str, args: &RobotArgs) -> Result<ExitCode, String> {
    let values = parse_numbers(text, "--ik")?;
    let [x, y, z, qx, qy, qz, qw] = values.as_slice() else {
        return Err(format!(
            "--ik needs 7 values x,y,z,qx,qy,qz,qw, got {}",
            values.len()
        ));
    };
    let quaternion = Quaternion::new(*qw, *qx, *qy, *qz);
    if quaternion.norm() < 1e-9 {
        return Err("--ik: the orientation quaternion is zero".into());
    }
    let target = Isometry3::from_parts(
        Translation3::new(*x, *y, *z),
        UnitQuaternion::from_quaternion(quaternion),
    );
    let link_name = match &args.link {
        Some(name) => name.clone(),
        None if model.link_id(PANDA_TCP_LINK).is_some() => PANDA_TCP_LINK.to_string(),
        None => return Err("--ik needs --link NAME for this robot".into()),
    };
    let link = model
        .link_id(&link_name)
        .ok_or_else(|| format!("--link: {} has no link `{link_name}`", model.name()))?;
    let solver = IkSolver::new(model, link)
        .map_err(|e| e.to_string())?
        .with_config(IkConfig {
            mode: if args.position_only {
                IkMode::PositionOnly
            } else {
                IkMode::Pose
            },
            ..IkConfig::default()
        });
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    match solver.solve_with(&target, None, &AcceptAll, &mut rng) {
        Ok(solution) => {
            if args.json {
                say!(
                    "{}",
                    json!({
                        "q": solution.q,
                        "joints": model.active_joint_names(),
                        "position_error_m": solution.position_error,
                        "angle_error_deg": solution.angle_error.to_degrees(),
                        "attempts": solution.attempts,
                    })
                );
            } else {
                for (name, value) in model.active_joint_names().iter().zip(&solution.q) {
                    say!("{name} = {value:.6}");
                }
                say!(
                    "position error {:.3e} m, angle error {:.4}°, {} attempt(s)",
                    solution.position_error,
                    solution.angle_error.to_degrees(),
                    solution.attempts
                );
            }
            Ok(ExitCode::from(EXIT_OK))
        }
        Err(
            error @ (IkError::NoSolution { .. }
            | IkError::OutOfReach { .. }
            | IkError::NonFiniteTarget),
        ) => {
            let message = error.to_string();
            if args.json {
                say!("{}", json!({ "error": message }));
            } else {
                say!("no solution: {message}");
            }
            Ok(ExitCode::from(EXIT_FAILED))
        }
        Err(other) => Err(other.to_string()),
    }
}

fn summary(model: &RobotModel, json: bool) {
    let joints: Vec<serde_json::Value> = model
        .joints()
        .iter()
        .map(|j| {
            json!({
                "name": j.name,
                "type": format!("{:?}", j.kind).to_ascii_lowercase(),
                "parent": model.link(j.parent).map(|l| l.name.clone()),
                "child": model.link(j.child).map(|l| l.name.clone()),
                "lower": j.limits.lower.is_finite().then_some(j.limits.lower),
                "upper": j.limits.upper.is_finite().then_some(j.limits.upper),
                "velocity": j.limits.velocity,
                "mimic": j.mimic.and_then(|m| model.joint(m.joint)).map(|s| s.name.clone()),
            })
        })
        .collect();
    if json {
        say!(
            "{}",
            json!({
                "name": model.name(),
                "dof": model.dof(),
                "active_joints": model.active_joint_names(),
                "links": model.links().iter().map(|l| l.name.as_str()).collect::<Vec<_>>(),
                "joints": joints,
                "collision_spheres": model.collision_spheres().len(),
            })
        );
        return;
    }
    say!(
        "robot `{}`: {} links, {} joints, {} DoF, {} collision spheres",
        model.name(),
        model.links().len(),
        model.joints().len(),
        model.dof(),
        model.collision_spheres().len()
    );
    say!(
        "links: {}",
        model
            .links()
            .iter()
            .map(|l| l.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    );
    say!("joints:");
    for j in model.joints() {
        let parent = model.link(j.parent).map_or("?", |l| l.name.as_str());
        let child = model.link(j.child).map_or("?", |l| l.name.as_str());
        let kind = format!("{:?}", j.kind).to_ascii_lowercase();
        let mut line = format!("  {:<22} {:<10} {parent} -> {child}", j.name, kind);
        if j.limits.lower.is_finite() && j.kind.is_movable() {
            line.push_str(&format!(
                "  [{:.4}, {:.4}] v={}",
                j.limits.lower, j.limits.upper, j.limits.velocity
            ));
        }
        if let Some(source) = j.mimic.and_then(|m| model.joint(m.joint)) {
            line.push_str(&format!("  mimics {}", source.name));
        }
        say!("{line}");
    }
}
