use imagine_tamp::geometry::collision::*;
use imagine_tamp::geometry::*;
use imagine_tamp::robot::*;
use imagine_tamp::scenario::reach::candidate_grasps;
use imagine_tamp::scenario::*;

#[test]
fn probe() {
    let layout = Layout::of(ScenarioKind::Clusters).unwrap();
    let reach = ReachChecker::panda(&layout.scene).unwrap();
    let model = reach.model();
    let tcp = model.require_link("panda_hand_tcp").unwrap();
    let solver = IkSolver::new(model, tcp).unwrap();
    let mut furniture = Scene::new("f");
    for f in layout.scene.fixtures() {
        furniture.insert_fixture(f.clone()).unwrap();
    }
    let world = CollisionWorld::new(&furniture);
    let checker = RobotCollisionChecker::new(model, &world, Pose::identity());
    for (shape, z) in [
        (Shape::cylinder(0.05, 0.07), 0.535),
        (Shape::cylinder(0.066, 0.10), 0.55),
    ] {
        let pose = imagine_tamp::geometry::pose::pose_from_translation(0.735, 0.0, z);
        for (kind, g) in candidate_grasps(&shape, &pose, &Pose::identity()) {
            match solver.solve(&g, 1) {
                Ok(s) => {
                    let rep = checker.report(&s.q).unwrap();
                    println!(
                        "{kind:?} {:?}: solved, free {} scene {:?} self {}",
                        g.translation.vector.z,
                        checker.is_free(&s.q),
                        rep.scene
                            .iter()
                            .map(|c| (c.sphere, c.object, c.distance))
                            .collect::<Vec<_>>(),
                        rep.self_contacts.len()
                    );
                }
                Err(e) => println!("{kind:?}: {e}"),
            }
        }
    }
}
