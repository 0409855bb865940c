//! Forward kinematics and Jacobians of the shipped Panda against an independent
//! implementation of Franka's published modified-DH table.

#![allow(clippy::expect_used)] // test helpers outside #[test] functions

use imagine_tamp::robot::{KinematicChain, RobotModel};
use nalgebra::{DVector, Isometry3, Matrix4, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const PI_2: f64 = std::f64::consts::FRAC_PI_2;

/// Franka's table (a_{i-1}, d_i, alpha_{i-1}) for joints 1..7 and the flange.
const DH: [(f64, f64, f64); 8] = [
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -PI_2),
    (0.0, 0.316, PI_2),
    (0.0825, 0.0, PI_2),
    (-0.0825, 0.384, -PI_2),
    (0.0, 0.0, PI_2),
    (0.088, 0.0, PI_2),
    (0.0, 0.107, 0.0),
];

const LIMITS: [(f64, f64); 7] = [
    (-2.8973, 2.8973),
    (-1.7628, 1.7628),
    (-2.8973, 2.8973),
    (-3.0718, -0.0698),
    (-2.8973, 2.8973),
    (-0.0175, 3.7525),
    (-2.8973, 2.8973),
];

/// Craig's modified DH transform written out as a plain 4×4 matrix.
fn craig(a: f64, d: f64, alpha: f64, theta: f64) -> Matrix4<f64> {
    let (st, ct) = theta.sin_cos();
    let (sa, ca) = alpha.sin_cos();
    Matrix4::new(
        ct,
        -st,
        0.0,
        a, //
        st * ca,
        ct * ca,
        -sa,
        -d * sa, //
        st * sa,
        ct * sa,
        ca,
        d * ca, //
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

/// Flange and TCP (hand rotated −45° about z, TCP 0.1034 m along z) from the DH table.
fn reference(q: &[f64; 7]) -> (Matrix4<f64>, Matrix4<f64>) {
    let mut t = Matrix4::identity();
    for (i, &(a, d, alpha)) in DH.iter().enumerate() {
        let theta = if i < 7 { q[i] } else { 0.0 };
        t *= craig(a, d, alpha, theta);
    }
    let flange = t;
    let hand = craig(0.0, 0.0, 0.0, -std::f64::consts::FRAC_PI_4);
    let tcp = flange * hand * craig(0.0, 0.1034, 0.0, 0.0);
    (flange, tcp)
}

fn random_arm(rng: &mut ChaCha8Rng) -> [f64; 7] {
    let mut q = [0.0; 7];
    for (v, (lo, hi)) in q.iter_mut().zip(LIMITS) {
        *v = rng.random_range(lo..=hi);
    }
    q
}

fn max_abs_diff(a: &Matrix4<f64>, b: &Isometry3<f64>) -> f64 {
    (a - b.to_homogeneous()).abs().max()
}

#[test]
fn panda_fk_matches_modified_dh_reference_on_1000_configurations() {
    let model = RobotModel::panda();
    let flange = model.link_id("panda_link8").expect("flange link");
    let tcp = model.link_id("panda_hand_tcp").expect("tcp link");
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut poses = Vec::new();
    let mut worst = 0.0_f64;
    for _ in 0..1000 {
        let arm = random_arm(&mut rng);
        let mut q = arm.to_vec();
        q.push(rng.random_range(0.0..=0.04));
        model
            .link_poses_into(&q, &mut poses)
            .expect("valid configuration");
        let (flange_ref, tcp_ref) = reference(&arm);
        worst = worst
            .max(max_abs_diff(&flange_ref, &poses[flange.0]))
            .max(max_abs_diff(&tcp_ref, &poses[tcp.0]));
    }
    assert!(
        worst < 1e-6,
        "largest deviation from the DH reference: {worst:e}"
    );
}

#[test]
fn panda_has_eight_values_and_datasheet_limits() {
    let model = RobotModel::panda();
    assert_eq!(model.dof(), 8);
    assert_eq!(
        model.active_joint_names(),
        [
            "panda_joint1",
            "panda_joint2",
            "panda_joint3",
            "panda_joint4",
            "panda_joint5",
            "panda_joint6",
            "panda_joint7",
            "panda_finger_joint1"
        ]
    );
    for (got, want) in model.joint_limits().iter().zip(LIMITS) {
        assert_eq!(*got, want);
    }
    assert_eq!(model.joint_limits()[7], (0.0, 0.04));
    let velocities = &model.velocity_limits()[..7];
    assert_eq!(velocities, [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61]);
}

#[test]
fn mimic_finger_mirrors_the_left_finger() {
    let model = RobotModel::panda();
    let mut q = model.neutral_configuration();
    q[7] = 0.03;
    let poses = model.link_poses(&q).expect("fk");
    let hand = poses[model.link_id("panda_hand").expect("hand").0];
    let left = poses[model.link_id("panda_leftfinger").expect("left").0];
    let right = poses[model.link_id("panda_rightfinger").expect("right").0];
    let left_local = hand.inverse() * left;
    let right_local = hand.inverse() * right;
    assert!((left_local.translation.vector - Vector3::new(0.0, 0.03, 0.0584)).norm() < 1e-12);
    assert!((right_local.translation.vector - Vector3::new(0.0, -0.03, 0.0584)).norm() < 1e-12);
}

#[test]
fn fk_rejects_wrong_length_and_non_finite_values() {
    let model = RobotModel::panda();
    assert!(model.link_poses(&[0.0; 7]).is_err());
    let mut q = model.neutral_configuration();
    q[2] = f64::NAN;
    assert!(model.link_poses(&q).is_err());
}

/// Compares the analytic Jacobian against central differences of the chain pose.
#[test]
fn jacobian_matches_finite_differences() {
    let model = RobotModel::panda();
    let tcp = model.link_id("panda_hand_tcp").expect("tcp");
    let chain = KinematicChain::new(&model, model.root(), tcp).expect("chain");
    assert_eq!(chain.dof(), 7);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let h = 1e-6;
    for _ in 0..50 {
        let q: Vec<f64> = random_arm(&mut rng).to_vec();
        let (pose, jacobian) = chain.pose_and_jacobian(&q).expect("jacobian");
        for c in 0..7 {
            let mut plus = q.clone();
            let mut minus = q.clone();
            plus[c] += h;
            minus[c] -= h;
            let p = chain.pose(&plus).expect("pose");
            let m = chain.pose(&minus).expect("pose");
            let linear = (p.translation.vector - m.translation.vector) / (2.0 * h);
            let angular = (p.rotation * m.rotation.inverse()).scaled_axis() / (2.0 * h);
            let column = jacobian.column(c);
            for r in 0..3 {
                assert!(
                    (column[r] - linear[r]).abs() < 1e-6,
                    "linear row {r} col {c}"
                );
                assert!(
                    (column[r + 3] - angular[r]).abs() < 1e-6,
                    "angular row {r} col {c}"
                );
            }
        }
        let full = model
            .link_pose(&[q.clone(), vec![0.0]].concat(), tcp)
            .expect("fk");
        assert!((full.translation.vector - pose.translation.vector).norm() < 1e-12);
    }
}

#[test]
fn model_jacobian_has_zero_columns_for_values_that_do_not_move_the_link() {
    let model = RobotModel::panda();
    let tcp = model.link_id("panda_hand_tcp").expect("tcp");
    let left = model.link_id("panda_leftfinger").expect("left finger");
    let q = DVector::from_vec(vec![0.1, -0.4, 0.2, -2.0, 0.3, 1.8, 0.5, 0.02]);
    let tcp_jacobian = model.jacobian(q.as_slice(), tcp).expect("jacobian");
    assert_eq!(tcp_jacobian.ncols(), 8);
    assert!(tcp_jacobian.column(7).norm() == 0.0);
    let finger_jacobian = model.jacobian(q.as_slice(), left).expect("jacobian");
    // The finger slides along the hand's y axis at unit rate.
    assert!((finger_jacobian.column(7).fixed_rows::<3>(0).norm() - 1.0).abs() < 1e-12);
}

#[test]
fn urdf_rpy_convention_matches_fixed_axis_xyz() {
    // Cross-check the loader's rpy against an explicit Rz·Ry·Rx product.
    let (roll, pitch, yaw) = (0.3, -0.7, 1.1);
    let explicit = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), pitch)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), roll);
    let urdf = format!(
        r#"<robot name="r"><link name="a"/><link name="b"/>
        <joint name="j" type="fixed"><parent link="a"/><child link="b"/>
        <origin xyz="1 2 3" rpy="{roll} {pitch} {yaw}"/></joint></robot>"#
    );
    let model = imagine_tamp::robot::UrdfLoader::new()
        .load_str(&urdf, "inline", None)
        .expect("load")
        .model;
    let pose = model.link_poses(&[]).expect("fk")[1];
    let want = Isometry3::from_parts(
        Translation3::new(1.0, 2.0, 3.0),
        UnitQuaternion::from_rotation_matrix(&explicit),
    );
    assert!((pose.to_homogeneous() - want.to_homogeneous()).abs().max() < 1e-12);
}
