//! URDF loading: simulator-shaped Panda and iiwa files, present and missing meshes,
//! and the structural errors a user can make.

#![allow(clippy::expect_used)] // test helpers outside #[test] functions

use std::path::PathBuf;

use imagine_tamp::robot::{
    GeometrySource, JointKind, MeshPolicy, RobotError, RobotModel, Shape, UrdfLoader,
};

fn data(path: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/urdf")).join(path)
}

#[test]
fn simulator_panda_with_missing_meshes_fails_by_default_naming_link_and_path() {
    let err = UrdfLoader::new()
        .load_file(data("franka_description/robots/panda_sim.urdf"))
        .expect_err("meshes are absent");
    match &err {
        RobotError::MeshNotFound {
            link, uri, tried, ..
        } => {
            assert_eq!(link, "panda_link0");
            assert_eq!(
                uri,
                "package://franka_description/meshes/collision/link0.stl"
            );
            assert!(tried.contains("franka_description/meshes/collision/link0.stl"));
        }
        other => panic!("expected MeshNotFound, got {other}"),
    }
    assert!(err.to_string().contains("panda_sim.urdf"));
}

#[test]
fn simulator_panda_loads_with_fallback_and_matches_the_shipped_kinematics() {
    let loaded = UrdfLoader::new()
        .mesh_policy(MeshPolicy::FallbackToPrimitive)
        .load_file(data("franka_description/robots/panda_sim.urdf"))
        .expect("fallback load");
    let model = &loaded.model;
    // 12 collision meshes and 12 visual meshes replaced.
    assert_eq!(loaded.warnings.len(), 24, "{:#?}", loaded.warnings);
    assert_eq!(model.root(), model.link_id("world").expect("world"));
    assert_eq!(model.dof(), 8);
    let finger2 = model.joint_id("panda_finger_joint2").expect("finger 2");
    assert!(model.joints()[finger2.0].mimic.is_some());
    let link3 = &model.links()[model.link_id("panda_link3").expect("link3").0];
    assert!(matches!(
        link3.collisions[0].source,
        GeometrySource::MeshFallback { .. }
    ));
    // The fallback sphere covers the span to the child joint (0.316 m away for link 2).
    let link2 = &model.links()[model.link_id("panda_link2").expect("link2").0];
    assert!(link2.collisions[0].shape.bounding_radius() > 0.316 / 2.0);

    let shipped = RobotModel::panda();
    let q = [0.3, -0.5, 0.4, -1.9, 0.2, 2.1, -0.6, 0.03];
    let a = model.link_poses(&q).expect("fk");
    let b = shipped.link_poses(&q).expect("fk");
    for name in ["panda_link8", "panda_hand_tcp", "panda_rightfinger"] {
        let pa = a[model.link_id(name).expect("link").0];
        let pb = b[shipped.link_id(name).expect("link").0];
        assert!(
            (pa.to_homogeneous() - pb.to_homogeneous()).abs().max() < 1e-9,
            "{name}"
        );
    }
}

#[test]
fn simulator_iiwa_loads_seven_revolute_joints_in_chain_order() {
    let loaded = UrdfLoader::new()
        .mesh_policy(MeshPolicy::FallbackToPrimitive)
        .load_file(data("iiwa_description/urdf/iiwa14.urdf"))
        .expect("fallback load");
    let model = loaded.model;
    assert_eq!(model.dof(), 7);
    let names: Vec<String> = (1..=7).map(|i| format!("lbr_iiwa_joint_{i}")).collect();
    assert_eq!(model.active_joint_names(), names);
    assert!(
        model
            .active_joints()
            .iter()
            .all(|j| model.joints()[j.0].kind == JointKind::Revolute)
    );
    let ee = model.link_id("lbr_iiwa_link_ee").expect("ee");
    let straight = model.link_pose(&[0.0; 7], ee).expect("fk");
    let height: f64 = 0.1575 + 0.2025 + 0.2045 + 0.2155 + 0.1845 + 0.2155 + 0.081 + 0.045;
    assert!((straight.translation.z - height).abs() < 1e-12);
    assert!((model.joint_limits()[1].1 - 120f64.to_radians()).abs() < 1e-6);
}

#[test]
fn present_meshes_become_convex_hulls_with_scale_and_package_resolution() {
    let loaded = UrdfLoader::new()
        .load_file(data("mesh_robot/robot.urdf"))
        .expect("meshes present");
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
    let model = loaded.model;
    let base = &model.links()[model.link_id("base").expect("base").0];
    match &base.collisions[0].shape {
        // The interior vertex of the OBJ is dropped; the scaled cube has 8 corners at ±0.1.
        Shape::ConvexHull { points } => {
            assert_eq!(points.len(), 8);
            assert!(
                points
                    .iter()
                    .all(|p| p.coords.amax() > 0.0999 && p.coords.amax() < 0.1001)
            );
        }
        other => panic!("expected a hull, got {other:?}"),
    }
    let arm = &model.links()[model.link_id("arm").expect("arm").0];
    assert!(matches!(
        arm.collisions[0].source,
        GeometrySource::Mesh { .. }
    ));
    match &arm.collisions[0].shape {
        Shape::ConvexHull { points } => assert_eq!(points.len(), 4),
        other => panic!("expected a hull, got {other:?}"),
    }
    // Only the sphere element feeds the sphere model.
    assert_eq!(model.collision_spheres().len(), 1);
    assert_eq!(model.joint_limits()[1], (f64::NEG_INFINITY, f64::INFINITY));
    let wheel = &model.links()[model.link_id("wheel").expect("wheel").0];
    assert!(matches!(wheel.collisions[0].shape, Shape::Capsule { .. }));
}

#[test]
fn package_roots_resolve_meshes_outside_the_urdf_tree() {
    let text = r#"<robot name="r"><link name="a"><collision><geometry>
        <mesh filename="package://mesh_robot/meshes/tetra.stl"/></geometry></collision></link></robot>"#;
    let no_root = UrdfLoader::new().load_str(text, "inline.urdf", None);
    assert!(matches!(no_root, Err(RobotError::MeshNotFound { .. })));
    let with_root = UrdfLoader::new()
        .package_root(data(""))
        .load_str(text, "inline.urdf", None)
        .expect("resolved through the package root");
    assert!(with_root.warnings.is_empty());
}

fn load_error(text: &str) -> RobotError {
    UrdfLoader::new()
        .load_str(text, "bad.urdf", None)
        .expect_err("invalid URDF")
}

#[test]
fn malformed_xml_is_reported_with_position() {
    let err = load_error("<robot name=\"r\"><link name=\"a\"></robot>");
    assert!(matches!(err, RobotError::Malformed { .. }), "{err}");
    let err = load_error("<robot name=\"r\"><link name=\"a\"/><joint name=\"j\" type=\"fixed\"");
    let text = err.to_string();
    assert!(text.starts_with("bad.urdf: malformed URDF"), "{text}");
    assert!(matches!(
        load_error("<model/>"),
        RobotError::Malformed { .. }
    ));
}

#[test]
fn unknown_and_unsupported_joint_types_name_the_joint() {
    let err = load_error(
        r#"<robot name="r"><link name="a"/><link name="b"/>
        <joint name="ball" type="ball"><parent link="a"/><child link="b"/></joint></robot>"#,
    );
    match err {
        RobotError::UnsupportedJointType { joint, kind, .. } => {
            assert_eq!((joint.as_str(), kind.as_str()), ("ball", "ball"));
        }
        other => panic!("{other}"),
    }
    let err = load_error(
        r#"<robot name="r"><link name="a"/><link name="b"/>
        <joint name="free" type="floating"><parent link="a"/><child link="b"/></joint></robot>"#,
    );
    assert!(matches!(err, RobotError::UnsupportedJointType { kind, .. } if kind == "floating"));
}

#[test]
fn missing_links_cycles_and_multiple_roots_are_errors() {
    let err = load_error(
        r#"<robot name="r"><link name="a"/>
        <joint name="j" type="fixed"><parent link="a"/><child link="ghost"/></joint></robot>"#,
    );
    assert!(
        matches!(&err, RobotError::MissingLink { joint, role: "child", link, .. } if joint == "j" && link == "ghost"),
        "{err}"
    );
    let err = load_error(
        r#"<robot name="r"><link name="a"/><link name="b"/><link name="c"/>
        <joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
        <joint name="cb" type="fixed"><parent link="c"/><child link="b"/></joint></robot>"#,
    );
    assert!(matches!(err, RobotError::MultipleParents { .. }), "{err}");
    let err = load_error(
        r#"<robot name="r"><link name="a"/><link name="b"/><link name="c"/>
        <joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
        <joint name="bc" type="fixed"><parent link="b"/><child link="c"/></joint>
        <joint name="ca" type="fixed"><parent link="c"/><child link="a"/></joint></robot>"#,
    );
    assert!(matches!(err, RobotError::Cycle { .. }), "{err}");
    let err = load_error(
        r#"<robot name="r"><link name="a"/><link name="b"/><link name="c"/><link name="d"/>
        <joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
        <joint name="cd" type="fixed"><parent link="c"/><child link="d"/></joint>
        <joint name="dc" type="fixed"><parent link="d"/><child link="c"/></joint></robot>"#,
    );
    assert!(
        matches!(
            err,
            RobotError::MultipleParents { .. } | RobotError::Cycle { .. }
        ),
        "{err}"
    );
    let err = load_error(r#"<robot name="r"><link name="a"/><link name="b"/></robot>"#);
    assert!(
        matches!(&err, RobotError::MultipleRoots { roots, .. } if roots == "a, b"),
        "{err}"
    );
    let err = load_error(r#"<robot name="r"><link name="a"/><link name="a"/></robot>"#);
    assert!(
        matches!(
            err,
            RobotError::DuplicateName {
                element: "link",
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn invalid_joint_data_is_rejected() {
    let err = load_error(
        r#"<robot name="r"><link name="a"/><link name="b"/>
        <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 0"/>
        <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#,
    );
    assert!(
        matches!(&err, RobotError::InvalidJoint { joint, .. } if joint == "j"),
        "{err}"
    );
    let err = load_error(
        r#"<robot name="r"><link name="a"/><link name="b"/>
        <joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint></robot>"#,
    );
    assert!(err.to_string().contains("needs a <limit>"), "{err}");
    let err = load_error(
        r#"<robot name="r"><link name="a"/><link name="b"/>
        <joint name="j" type="prismatic"><parent link="a"/><child link="b"/>
        <limit lower="1" upper="-1" effort="1" velocity="1"/></joint></robot>"#,
    );
    assert!(err.to_string().contains("exceeds upper limit"), "{err}");
    let err = load_error(
        r#"<robot name="r"><link name="a"/><link name="b"/>
        <joint name="j" type="prismatic"><parent link="a"/><child link="b"/>
        <limit lower="0" upper="1" effort="1" velocity="1"/><mimic joint="nope"/></joint></robot>"#,
    );
    assert!(err.to_string().contains("mimics joint `nope`"), "{err}");
}

#[test]
fn unreadable_file_names_the_path() {
    let err = UrdfLoader::new()
        .load_file(data("does_not_exist.urdf"))
        .expect_err("missing file");
    assert!(matches!(err, RobotError::Io { .. }));
    assert!(err.to_string().contains("does_not_exist.urdf"));
}

#[test]
fn shipped_panda_is_small_and_has_the_sphere_model() {
    let model = RobotModel::panda();
    let spheres = model.collision_spheres();
    assert!((50..=65).contains(&spheres.len()), "{}", spheres.len());
    // Every arm link and the hand carry spheres; nothing is a mesh.
    for name in [
        "panda_link0",
        "panda_link3",
        "panda_link7",
        "panda_hand",
        "panda_leftfinger",
    ] {
        let id = model.link_id(name).expect("link");
        assert!(
            spheres.iter().any(|s| s.link == id),
            "{name} has no spheres"
        );
    }
    for link in model.links() {
        for g in link.collisions.iter().chain(&link.visuals) {
            assert!(!matches!(g.shape, Shape::ConvexHull { .. }));
        }
    }
}

#[test]
fn panda_ready_pose_has_no_self_collision_outside_the_ignore_list() {
    use imagine_tamp::robot::panda::PANDA_READY_ARM;
    let model = RobotModel::panda();
    let mut q = PANDA_READY_ARM.to_vec();
    q.push(0.04);
    let poses = model.link_poses(&q).expect("fk");
    let mut centers = Vec::new();
    model.sphere_centers_into(&poses, &mut centers);
    let spheres = model.collision_spheres();
    for i in 0..spheres.len() {
        for j in (i + 1)..spheres.len() {
            let (a, b) = (spheres[i], spheres[j]);
            if a.link == b.link || model.is_self_collision_ignored(a.link, b.link) {
                continue;
            }
            let gap = (centers[i] - centers[j]).norm() - a.radius - b.radius;
            assert!(
                gap > 0.0,
                "links {:?} and {:?} overlap at the ready pose",
                a.link,
                b.link
            );
        }
    }
    let tcp = model.link_id("panda_hand_tcp").expect("tcp");
    let hand = model.link_id("panda_hand").expect("hand");
    let link5 = model.link_id("panda_link5").expect("link5");
    assert!(model.is_self_collision_ignored(tcp, hand));
    assert!(!model.is_self_collision_ignored(hand, link5));
}
