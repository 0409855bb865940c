//! The particle belief and semantic shaping on the shipped shelf scene, and the semantic
//! scorers (the OpenAI-compatible one against a local stub server; no network).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers outside #[test] functions

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::mpsc;
use std::time::Duration;

use base64::Engine as _;
use imagine_tamp::belief::{
    BeliefConfig, BeliefError, ClusterOption, NoSemantics, ObjectDescription, OpenAiConfig,
    OpenAiScorer, ParticleBelief, SEMANTIC_EPSILON, ScorerImage, SemanticAnswer, SemanticQuery,
    SemanticScorer, SemanticShaping, SensingView, SimulatedScorer, SimulatedTruth,
    SupportSelection, SupportSet, TargetModel,
};
use imagine_tamp::geometry::collision::CollisionWorld;
use imagine_tamp::geometry::{Pose, Scene};
use imagine_tamp::render::{PreparedScene, RenderFilter, RgbImage, Segmentation, Viewpoint};
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};

fn shelf_scene() -> Scene {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/shelf/scene.toml");
    Scene::load(std::path::Path::new(path)).unwrap()
}

fn tier_config(n: usize) -> BeliefConfig {
    BeliefConfig {
        num_particles: n,
        supports: SupportSelection::Named(vec!["shelf.tier0".into()]),
        ..BeliefConfig::default()
    }
}

fn view(scene: &Scene, eye: [f64; 3], look_at: [f64; 3]) -> SensingView {
    let viewpoint = Viewpoint::aimed(
        Point3::from(eye),
        Point3::from(look_at),
        &Vector3::z(),
        &Vector3::x(),
    )
    .unwrap();
    SensingView::from_viewpoint(scene, &viewpoint).unwrap()
}

/// The robot's first look into the shelf, from in front of the tier.
fn front_view(scene: &Scene) -> SensingView {
    view(scene, [0.25, 0.0, 0.68], [0.7, 0.0, 0.55])
}

fn standing_at(x: f64, y: f64) -> Pose {
    Pose::from_parts(Translation3::new(x, y, 0.55), UnitQuaternion::identity())
}

/// Whether the target at `pose` stands on its support and clear of every known object.
fn is_free_supported(scene: &Scene, belief: &ParticleBelief, pose: &Pose) -> bool {
    let target = belief.target();
    let world = CollisionWorld::new(scene);
    let ignore = [scene.target().unwrap().id()];
    let lifted = Pose::from_parts(
        Translation3::from(pose.translation.vector + Vector3::z() * 1e-3),
        pose.rotation,
    );
    belief.supports().locate(target, pose).is_some()
        && !world.shape_collides(target.shape(), &lifted, &ignore)
}

#[test]
fn initial_particles_are_free_supported_and_repeat_with_the_seed() {
    let scene = shelf_scene();
    let belief = ParticleBelief::for_scene_target(&scene, tier_config(400), 11).unwrap();
    assert_eq!(belief.len(), 400);
    for (particle, weight) in belief.iter() {
        assert_eq!(weight, 1.0 / 400.0);
        assert!(is_free_supported(&scene, &belief, particle.pose()));
        assert!(
            (particle.position().z - 0.55).abs() < 1e-12,
            "stands on the tier"
        );
    }
    let again = ParticleBelief::for_scene_target(&scene, tier_config(400), 11).unwrap();
    assert_eq!(belief.particles(), again.particles());
    let other = ParticleBelief::for_scene_target(&scene, tier_config(400), 12).unwrap();
    assert_ne!(belief.particles(), other.particles());
    // Spread over the whole tier: both halves of its width hold particles.
    let left = belief.iter().filter(|(p, _)| p.position().y > 0.0).count();
    assert!((100..300).contains(&left), "{left} of 400 on the left half");
}

#[test]
fn default_supports_include_the_open_top_of_the_shelf() {
    let scene = shelf_scene();
    let config = BeliefConfig {
        num_particles: 300,
        ..BeliefConfig::default()
    };
    let belief = ParticleBelief::for_scene_target(&scene, config, 1).unwrap();
    let names: Vec<&str> = belief
        .supports()
        .areas()
        .iter()
        .map(|a| a.name.as_str())
        .collect();
    assert_eq!(names, ["shelf.tier0", "shelf.tier1"]);
    let on_top = belief.iter().filter(|(p, _)| p.position().z > 0.9).count();
    assert!(on_top > 50 && on_top < 250, "{on_top}");
}

#[test]
fn a_full_support_is_reported_not_looped_on() {
    let scene = shelf_scene();
    // A target as large as the tier cannot stand anywhere among the occluders.
    let huge = TargetModel::new(
        "crate",
        imagine_tamp::geometry::Shape::cuboid(0.34, 0.34, 0.2),
    )
    .unwrap();
    let config = BeliefConfig {
        max_attempts_per_particle: 50,
        ..tier_config(10)
    };
    let result = ParticleBelief::new(&scene, huge, config, 0);
    assert!(
        matches!(result, Err(BeliefError::NoFreeLocation { found: 0, .. })),
        "{result:?}"
    );
}

#[test]
fn visibility_equals_rendering_the_target_into_the_known_scene() {
    let scene = shelf_scene();
    let belief = ParticleBelief::for_scene_target(&scene, tier_config(120), 5).unwrap();
    let view = front_view(&scene);
    let pixels = belief.target_pixels(&view).unwrap();
    let known = PreparedScene::with_filter(&scene, &RenderFilter::all().hide_target(true)).unwrap();
    let target = belief.target();
    let id = view.hypothesis_id();
    let (mut seen, mut hidden) = (0, 0);
    for (particle, counted) in belief.particles().iter().zip(&pixels) {
        let mut combined = known.clone();
        combined
            .push(
                id,
                target.name(),
                particle.pose(),
                target.shape(),
                [0.8, 0.2, 0.2],
            )
            .unwrap();
        assert_eq!(
            counted.visible,
            combined.count_object_pixels(id, view.camera())
        );
        let mut alone = PreparedScene::empty(Some(id));
        alone
            .push(
                id,
                target.name(),
                particle.pose(),
                target.shape(),
                [0.8, 0.2, 0.2],
            )
            .unwrap();
        assert_eq!(
            counted.silhouette,
            alone.count_object_pixels(id, view.camera())
        );
        assert!(counted.visible <= counted.silhouette);
        if counted.visible >= 10 {
            seen += 1;
        } else if counted.visible == 0 {
            hidden += 1;
        }
    }
    assert!(seen > 10 && hidden > 10, "{seen} seen, {hidden} hidden");
    // The real target hides behind the cereal box from this view.
    let true_pose = *scene.target().unwrap().pose();
    assert_eq!(view.target_pixels(target, &true_pose).unwrap().visible, 0);
}

#[test]
fn a_failed_detection_scales_visible_particles_by_one_minus_p_det() {
    let scene = shelf_scene();
    let config = BeliefConfig {
        resample_threshold: 0.0,
        ..tier_config(300)
    };
    let mut belief = ParticleBelief::for_scene_target(&scene, config, 3).unwrap();
    let view = front_view(&scene);
    let nu = belief.visibilities(&view).unwrap();
    assert!(nu.iter().all(|v| *v == 0.0 || *v == 1.0));
    let visible = nu.iter().filter(|v| **v == 1.0).count();
    assert!(visible > 20 && visible < 280, "{visible}");
    let report = belief.update_failed_detection(&view, 0.9).unwrap();
    assert!(!report.resampled);
    assert_eq!(
        report.visible_particles,
        nu.iter().filter(|v| **v > 0.0).count()
    );
    // Prior P(detect) = Σ w p_det ν = 0.9 · visible / N.
    assert!((report.detection_probability - 0.9 * visible as f64 / 300.0).abs() < 1e-12);
    // Unnormalised: 0.1/N for visible, 1/N for hidden; Σ = (0.1 V + H) / N.
    let total = (0.1 * visible as f64 + (300 - visible) as f64) / 300.0;
    for (w, v) in belief.weights().iter().zip(&nu) {
        let expected = (1.0 - 0.9 * v) / 300.0 / total;
        assert!((w - expected).abs() < 1e-15, "{w} vs {expected}");
    }
    assert!((belief.weights().iter().sum::<f64>() - 1.0).abs() < 1e-12);
    assert!(matches!(
        belief.update_failed_detection(&view, 1.2),
        Err(BeliefError::InvalidParameter { name: "p_det", .. })
    ));
}

#[test]
fn resampling_repeats_with_the_seed_on_any_thread_count_and_stays_free() {
    let scene = shelf_scene();
    let config = BeliefConfig {
        resample_threshold: 1.0,
        ..tier_config(300)
    };
    let view = front_view(&scene);
    let run = |seed: u64, threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut belief =
                ParticleBelief::for_scene_target(&scene, config.clone(), seed).unwrap();
            let report = belief.update_failed_detection(&view, 0.95).unwrap();
            assert!(report.resampled);
            belief
        })
    };
    let one = run(21, 1);
    let two = run(21, 2);
    assert_eq!(one.particles(), two.particles());
    assert_eq!(one.weights(), two.weights());
    assert_ne!(one.particles(), run(22, 2).particles());
    assert!(one.weights().iter().all(|w| *w == 1.0 / 300.0));
    assert!((one.effective_sample_size() - 300.0).abs() < 1e-9);
    for particle in one.particles() {
        assert!(is_free_supported(&scene, &one, particle.pose()));
    }
    // The particles in plain view were mostly resampled away.
    let before = ParticleBelief::for_scene_target(&scene, config.clone(), 21).unwrap();
    let count_visible = |b: &ParticleBelief| {
        b.visibilities(&view)
            .unwrap()
            .iter()
            .filter(|v| **v > 0.0)
            .count()
    };
    assert!(count_visible(&one) * 3 < count_visible(&before));
}

#[test]
fn an_update_that_zeroes_every_weight_is_refused() {
    let scene = shelf_scene();
    let target = TargetModel::from_scene(&scene).unwrap();
    let supports = SupportSet::from_scene(
        &scene,
        &SupportSelection::Named(vec!["shelf.tier0".into()]),
        &target,
    )
    .unwrap();
    let poses = vec![(standing_at(0.6, 0.3), 1.0), (standing_at(0.62, 0.31), 3.0)];
    let mut belief =
        ParticleBelief::from_weighted_particles(target, supports, poses, tier_config(2), 0)
            .unwrap();
    assert_eq!(belief.weights(), [0.25, 0.75]);
    let above = view(&scene, [0.61, 0.3, 0.8], [0.61, 0.3, 0.55]);
    assert_eq!(belief.visibilities(&above).unwrap(), [1.0, 1.0]);
    let result = belief.update_failed_detection(&above, 1.0);
    assert!(
        matches!(result, Err(BeliefError::Degenerate { .. })),
        "{result:?}"
    );
    assert_eq!(belief.weights(), [0.25, 0.75], "unchanged");
    // With p_det < 1 the same observation is a valid update.
    belief.update_failed_detection(&above, 0.5).unwrap();
    assert!((belief.weights()[0] - 0.25).abs() < 1e-12);
    let negative = ParticleBelief::from_weighted_particles(
        belief.target().clone(),
        belief.supports().clone(),
        vec![(standing_at(0.6, 0.3), -1.0)],
        tier_config(1),
        0,
    );
    assert!(matches!(
        negative,
        Err(BeliefError::InvalidWeight { index: 0, .. })
    ));
}

#[test]
fn a_detection_replaces_the_hypotheses_with_the_observed_pose() {
    let scene = shelf_scene();
    let mut belief = ParticleBelief::for_scene_target(&scene, tier_config(100), 2).unwrap();
    let observed = *scene.target().unwrap().pose();
    belief.observe_detection(observed);
    assert_eq!(belief.len(), 1);
    let (best, weight) = belief.most_likely().unwrap();
    assert_eq!(*best.pose(), observed);
    assert_eq!(weight, 1.0);
    assert_eq!(belief.detected(), Some(&observed));
    let summary = belief.summary();
    assert!(summary.detected);
    assert_eq!(summary.effective_sample_size, 1.0);
    assert_eq!(summary.entropy, 0.0);
    assert!(
        summary.to_string().starts_with("target detected"),
        "{summary}"
    );
    assert_eq!(
        summary.top_mode.and_then(|m| m.support).as_deref(),
        Some("shelf.tier0")
    );
    belief.reinitialise(&scene).unwrap();
    assert_eq!(belief.len(), 100);
    assert!(belief.detected().is_none());
}

#[test]
fn semantic_shaping_moves_the_mass_behind_the_named_occluder() {
    let scene = shelf_scene();
    let config = BeliefConfig {
        resample_threshold: 0.0,
        ..tier_config(600)
    };
    let mut belief = ParticleBelief::for_scene_target(&scene, config, 9).unwrap();
    let view = front_view(&scene);
    let fresh = belief.summary();
    assert!((fresh.effective_sample_size - 600.0).abs() < 1e-9);
    assert!((fresh.entropy - 600f64.ln()).abs() < 1e-9);
    let shaping = SemanticShaping::new(&SemanticAnswer::ranked(["cereal_box"]), 2.0).unwrap();
    let ell = belief.semantic_likelihoods(&view, &shaping);
    let inside = ell.iter().filter(|l| **l == 1.0).count();
    // Bounding-ball cones are generous: about a fifth of the tier lies in this one.
    assert!(
        inside > 5 && inside < 300,
        "{inside} particles behind the cereal box"
    );
    let report = belief.shape_semantically(&view, &shaping).unwrap();
    assert!(report.semantic_applied && !report.resampled);
    // w̄_i / w̄_j = ((ε + 1) / ε)^2 between a particle behind the box and one behind nothing.
    let i = ell.iter().position(|l| *l == 1.0).unwrap();
    let j = ell.iter().position(|l| *l == 0.0).unwrap();
    let ratio = belief.weights()[i] / belief.weights()[j];
    let expected = ((SEMANTIC_EPSILON + 1.0) / SEMANTIC_EPSILON).powi(2);
    assert!(
        (ratio / expected - 1.0).abs() < 1e-9,
        "{ratio} vs {expected}"
    );
    let mass_inside: f64 = belief
        .weights()
        .iter()
        .zip(&ell)
        .filter(|(_, l)| **l == 1.0)
        .map(|(w, _)| w)
        .sum();
    assert!(mass_inside > 0.99, "{mass_inside}");
    // The ghost target now stands behind the cereal box.
    let (ghost, _) = belief.most_likely().unwrap();
    let cereal = view
        .occlusion_cones()
        .iter()
        .find(|c| c.name == "cereal_box")
        .unwrap();
    assert!(cereal.contains(&ghost.position()));
    let summary = belief.summary();
    assert!(summary.entropy < fresh.entropy - 1.0);
    assert!(summary.to_string().contains("mode"), "{summary}");
    // An abstention or λ_sem = 0 leaves the weights alone.
    let before = belief.weights().to_vec();
    let none = SemanticShaping::new(&SemanticAnswer::abstain("off"), 2.0).unwrap();
    assert!(
        !belief
            .shape_semantically(&view, &none)
            .unwrap()
            .semantic_applied
    );
    assert_eq!(belief.weights(), before.as_slice());
}

#[test]
fn the_scorer_image_never_shows_the_hidden_target() {
    let scene = shelf_scene();
    let target = TargetModel::from_scene(&scene).unwrap();
    let above = view(&scene, [0.8, 0.01, 0.8], [0.8, 0.01, 0.55]);
    let strict = RenderFilter::all();
    let leak = SemanticQuery::from_scene(&scene, above.camera(), &strict, &target, Vec::new());
    match leak {
        Err(BeliefError::TargetVisibleToScorer { pixels, target }) => {
            assert!(pixels > 100, "{pixels}");
            assert_eq!(target, "soup_can");
        }
        other => panic!("expected the leak to be refused, got {other:?}"),
    }
    let hidden = RenderFilter::all().hide_target(true);
    let query =
        SemanticQuery::from_scene(&scene, above.camera(), &hidden, &target, Vec::new()).unwrap();
    let soup = scene.find("soup_can").unwrap().id();
    assert!(!query.image.visible_objects().contains(&soup));
    // From the front the can hides behind the cereal box: the real image passes as it is.
    let front = front_view(&scene);
    let query =
        SemanticQuery::from_scene(&scene, front.camera(), &strict, &target, Vec::new()).unwrap();
    let names: Vec<&str> = query.candidates.iter().map(|c| c.name.as_str()).collect();
    assert!(names.contains(&"cereal_box"), "{names:?}");
    assert!(!names.contains(&"soup_can"));
    assert!(
        names.iter().all(|n| !n.contains('/')),
        "no fixtures: {names:?}"
    );
    assert_eq!(query.target.label.as_deref(), Some("soup can"));
    let png = query.image.png_bytes().unwrap();
    assert_eq!(png.get(..8), Some(&[137, 80, 78, 71, 13, 10, 26, 10][..]));
    // Handing over any image with its segmentation is checked the same way.
    let prepared = PreparedScene::new(&scene).unwrap();
    let segmentation = prepared.segment(above.camera());
    let rgb = RgbImage::filled(64, 64, [0; 3]);
    assert!(matches!(
        ScorerImage::verified(rgb.clone(), &segmentation, Some(soup), "soup_can"),
        Err(BeliefError::TargetVisibleToScorer { .. })
    ));
    assert!(matches!(
        ScorerImage::verified(
            rgb,
            &Segmentation::background(32, 32),
            Some(soup),
            "soup_can"
        ),
        Err(BeliefError::ScorerImageSize { .. })
    ));
}

fn describe(name: &str) -> ObjectDescription {
    ObjectDescription {
        name: name.into(),
        label: None,
        colour: "red".into(),
        shape: "box".into(),
    }
}

fn plain_query(candidates: &[&str], clusters: Vec<ClusterOption>) -> SemanticQuery {
    SemanticQuery {
        image: ScorerImage::verified(
            RgbImage::filled(4, 4, [10; 3]),
            &Segmentation::background(4, 4),
            None,
            "soup_can",
        )
        .unwrap(),
        target: ObjectDescription {
            label: Some("soup can".into()),
            ..describe("soup_can")
        },
        candidates: candidates.iter().map(|c| describe(c)).collect(),
        clusters,
    }
}

/// `k` successes in `n` trials are consistent with probability `p` (within 4 σ).
fn consistent(k: usize, n: usize, p: f64) -> bool {
    let sigma = (p * (1.0 - p) / n as f64).sqrt();
    (k as f64 / n as f64 - p).abs() <= 4.0 * sigma + 1e-12
}

#[test]
fn the_simulated_scorer_is_right_as_often_as_configured() {
    let query = plain_query(&["a", "b", "c", "truth"], Vec::new());
    let n = 3000;
    for accuracy in [0.0, 0.3, 0.8, 1.0] {
        let mut wrong = [0usize; 3];
        let mut correct = 0;
        for seed in 0..n {
            let mut scorer =
                SimulatedScorer::new(SimulatedTruth::Occluder("truth".into()), accuracy, seed)
                    .unwrap();
            let answer = scorer.score(&query).unwrap();
            assert_eq!(answer.scores().len(), 1);
            match answer.top() {
                Some("truth") => correct += 1,
                Some("a") => wrong[0] += 1,
                Some("b") => wrong[1] += 1,
                Some("c") => wrong[2] += 1,
                other => panic!("unexpected pick {other:?}"),
            }
        }
        assert!(
            consistent(correct, n as usize, accuracy),
            "{accuracy}: {correct}/{n}"
        );
        let wrong_total: usize = wrong.iter().sum();
        for w in wrong {
            assert!(
                consistent(w, wrong_total.max(1), 1.0 / 3.0) || wrong_total == 0,
                "{wrong:?}"
            );
        }
    }
    // A true occluder the camera cannot see is never named.
    let unseen = plain_query(&["a", "b"], Vec::new());
    let mut scorer =
        SimulatedScorer::new(SimulatedTruth::Occluder("truth".into()), 1.0, 0).unwrap();
    for _ in 0..50 {
        assert_ne!(scorer.score(&unseen).unwrap().top(), Some("truth"));
    }
    // Longer rankings list the others after the pick, with the paper's scores.
    let mut scorer = SimulatedScorer::new(SimulatedTruth::Occluder("truth".into()), 1.0, 4)
        .unwrap()
        .with_ranked_length(3);
    let answer = scorer.score(&query).unwrap();
    let scores: Vec<f64> = answer.scores().iter().map(|(_, s)| *s).collect();
    assert_eq!(scores, [1.0, 0.1, 0.05]);
    assert_eq!(answer.top(), Some("truth"));
    assert!(SimulatedScorer::new(SimulatedTruth::Occluder("t".into()), 1.1, 0).is_err());
}

#[test]
fn the_simulated_scorer_picks_clusters_and_repeats_with_its_seed() {
    let cluster = |name: &str, members: &[&str]| ClusterOption {
        name: name.into(),
        members: members.iter().map(|m| m.to_string()).collect(),
    };
    let clusters = vec![
        cluster("left", &["cyl1", "cyl2"]),
        cluster("middle", &["cube1", "cube2"]),
        cluster("right", &["pyr1"]),
    ];
    let query = plain_query(&["cyl1", "cyl2", "cube1", "cube2", "pyr1"], clusters);
    let n = 3000;
    let correct = (0..n)
        .filter(|seed| {
            let mut scorer =
                SimulatedScorer::new(SimulatedTruth::Cluster("middle".into()), 0.7, *seed).unwrap();
            let answer = scorer.score(&query).unwrap();
            answer.score("cube1") == 1.0 && answer.score("cube2") == 1.0
        })
        .count();
    assert!(consistent(correct, n as usize, 0.7), "{correct}/{n}");
    let answers = |seed| {
        let mut scorer =
            SimulatedScorer::new(SimulatedTruth::Cluster("middle".into()), 0.5, seed).unwrap();
        (0..20)
            .map(|_| scorer.score(&query).unwrap())
            .collect::<Vec<_>>()
    };
    assert_eq!(answers(5), answers(5));
    assert_ne!(answers(5), answers(6));
    let mut lost = SimulatedScorer::new(SimulatedTruth::Cluster("nowhere".into()), 0.7, 0).unwrap();
    assert!(matches!(
        lost.score(&query),
        Err(BeliefError::SimulatedTruth { .. })
    ));
    assert!(!NoSemantics.score(&query).unwrap().is_informative());
}

/// What the stub server does with each connection, in order.
enum Reply {
    /// Answers with this status and body.
    Status(u16, String),
    /// Reads the request and never answers (until the stub is dropped).
    Hold,
}

struct Stub {
    url: String,
    requests: mpsc::Receiver<String>,
    _release: mpsc::Sender<()>,
}

impl Stub {
    fn start(replies: Vec<Reply>) -> Self {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let url = format!("http://{}/v1", listener.local_addr().unwrap());
        let (request_tx, requests) = mpsc::channel();
        let (release, release_rx) = mpsc::channel::<()>();
        std::thread::spawn(move || {
            for reply in replies {
                let Ok((mut stream, _)) = listener.accept() else {
                    return;
                };
                let _ = request_tx.send(read_request(&mut stream));
                match reply {
                    Reply::Status(code, body) => {
                        let _ = write!(
                            stream,
                            "HTTP/1.1 {code} Stub\r\nContent-Type: application/json\r\n\
                             Content-Length: {}\r\nConnection: close\r\n\r\n{body}",
                            body.len()
                        );
                    }
                    // Blocks until the test drops the stub (no timer involved).
                    Reply::Hold => {
                        let _ = release_rx.recv();
                    }
                }
            }
        });
        Self {
            url,
            requests,
            _release: release,
        }
    }

    fn received(&self) -> Vec<String> {
        self.requests.try_iter().collect()
    }
}

fn read_request(stream: &mut TcpStream) -> String {
    stream
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    let mut data = Vec::new();
    let mut chunk = [0u8; 4096];
    loop {
        let text = String::from_utf8_lossy(&data).to_string();
        if let Some(end) = text.find("\r\n\r\n") {
            let length = text[..end]
                .lines()
                .find_map(|l| {
                    let (key, value) = l.split_once(':')?;
                    key.eq_ignore_ascii_case("content-length")
                        .then(|| value.trim().parse::<usize>().ok())
                        .flatten()
                })
                .unwrap_or(0);
            if data.len() >= end + 4 + length {
                return text;
            }
        }
        match stream.read(&mut chunk) {
            Ok(0) | Err(_) => return String::from_utf8_lossy(&data).to_string(),
            Ok(k) => data.extend_from_slice(&chunk[..k]),
        }
    }
}

fn chat_reply(content: &str) -> Reply {
    let body = serde_json::json!({
        "id": "x",
        "object": "chat.completion",
        "choices": [{"index": 0, "message": {"role": "assistant", "content": content}}]
    });
    Reply::Status(200, body.to_string())
}

fn scorer(url: &str, retries: u32, timeout: Duration) -> OpenAiScorer {
    OpenAiScorer::new(OpenAiConfig {
        base_url: url.into(),
        model: "stub-vl".into(),
        api_key: Some("secret-token".into()),
        timeout,
        retries,
        retry_backoff: Duration::ZERO,
        ..OpenAiConfig::default()
    })
    .unwrap()
}

fn shelf_query() -> SemanticQuery {
    let scene = shelf_scene();
    let target = TargetModel::from_scene(&scene).unwrap();
    let front = front_view(&scene);
    SemanticQuery::from_scene(
        &scene,
        front.camera(),
        &RenderFilter::all(),
        &target,
        Vec::new(),
    )
    .unwrap()
}

#[test]
fn the_openai_scorer_sends_the_image_and_reads_a_ranking() {
    let stub = Stub::start(vec![chat_reply(
        "```json\n{\"ranking\": [\"cereal_box\", \"tea_box\"]}\n```",
    )]);
    let query = shelf_query();
    let mut scorer = scorer(&stub.url, 0, Duration::from_secs(10));
    let answer = scorer.score(&query).unwrap();
    assert_eq!(
        answer,
        SemanticAnswer::Ranked(vec![("cereal_box".into(), 1.0), ("tea_box".into(), 0.1)])
    );
    let requests = stub.received();
    assert_eq!(requests.len(), 1);
    let request = &requests[0];
    assert!(
        request.starts_with("POST /v1/chat/completions "),
        "{request}"
    );
    assert!(request.contains("Bearer secret-token"));
    let body: serde_json::Value =
        serde_json::from_str(request.split_once("\r\n\r\n").unwrap().1).unwrap();
    assert_eq!(body["model"], "stub-vl");
    let text = body["messages"][1]["content"][0]["text"].as_str().unwrap();
    assert!(
        text.contains("soup can") && text.contains("\"cereal_box\""),
        "{text}"
    );
    let url = body["messages"][1]["content"][1]["image_url"]["url"]
        .as_str()
        .unwrap();
    let png = base64::engine::general_purpose::STANDARD
        .decode(url.strip_prefix("data:image/png;base64,").unwrap())
        .unwrap();
    assert_eq!(png, query.image.png_bytes().unwrap());
}

#[test]
fn the_openai_scorer_falls_back_on_garbage() {
    let stub = Stub::start(vec![chat_reply("I think it is probably somewhere.")]);
    let mut scorer = scorer(&stub.url, 2, Duration::from_secs(10));
    let answer = scorer.score(&shelf_query()).unwrap();
    match &answer {
        SemanticAnswer::Abstain { reason } => assert!(reason.contains("unparsable"), "{reason}"),
        other => panic!("expected a fallback, got {other}"),
    }
    assert_eq!(
        stub.received().len(),
        1,
        "an unparsable answer is not retried"
    );
}

#[test]
fn the_openai_scorer_retries_server_errors_but_not_refusals() {
    let stub = Stub::start(vec![
        Reply::Status(503, "{\"error\": \"loading model\"}".into()),
        chat_reply("{\"ranking\": [\"tea_box\"]}"),
    ]);
    let mut retrying = scorer(&stub.url, 1, Duration::from_secs(10));
    assert_eq!(
        retrying.score(&shelf_query()).unwrap().top(),
        Some("tea_box")
    );
    assert_eq!(stub.received().len(), 2);

    let stub = Stub::start(vec![Reply::Status(401, "{\"error\": \"bad key\"}".into())]);
    let mut refused = scorer(&stub.url, 3, Duration::from_secs(10));
    match refused.score(&shelf_query()).unwrap() {
        SemanticAnswer::Abstain { reason } => assert!(reason.contains("HTTP 401"), "{reason}"),
        other => panic!("expected a fallback, got {other}"),
    }
    assert_eq!(stub.received().len(), 1);
}

#[test]
fn the_openai_scorer_falls_back_when_unreachable() {
    let port = TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    // The listener is gone: connections to the port are refused.
    let mut scorer = scorer(
        &format!("http://127.0.0.1:{port}/v1"),
        1,
        Duration::from_secs(5),
    );
    match scorer.score(&shelf_query()).unwrap() {
        SemanticAnswer::Abstain { reason } => {
            assert!(
                reason.contains("unreachable") && reason.contains("2 tries"),
                "{reason}"
            )
        }
        other => panic!("expected a fallback, got {other}"),
    }
}

#[test]
fn the_openai_scorer_gives_up_after_its_timeout() {
    let stub = Stub::start(vec![Reply::Hold]);
    let mut scorer = scorer(&stub.url, 0, Duration::from_millis(300));
    match scorer.score(&shelf_query()).unwrap() {
        SemanticAnswer::Abstain { reason } => assert!(reason.contains("timed out"), "{reason}"),
        other => panic!("expected a fallback, got {other}"),
    }
    assert_eq!(stub.received().len(), 1);
}

#[test]
fn the_openai_scorer_reads_cluster_answers() {
    let stub = Stub::start(vec![chat_reply("{\"cluster\": \"right\"}")]);
    let mut query = shelf_query();
    query.clusters = vec![
        ClusterOption {
            name: "left".into(),
            members: vec!["coffee_can".into(), "juice_carton".into()],
        },
        ClusterOption {
            name: "right".into(),
            members: vec!["cracker_box".into(), "sauce_bottle".into()],
        },
    ];
    let mut scorer = scorer(&stub.url, 0, Duration::from_secs(10));
    let answer = scorer.score(&query).unwrap();
    assert_eq!(
        answer,
        SemanticAnswer::Cluster(vec!["cracker_box".into(), "sauce_bottle".into()])
    );
    let request = stub.received().remove(0);
    assert!(
        request.contains("{\\\"cluster\\\": \\\"name\\\"}"),
        "{request}"
    );
}

#[test]
fn a_capture_with_two_camera_poses_downweights_by_the_mean_visibility() {
    let scene = shelf_scene();
    let config = BeliefConfig {
        resample_threshold: 0.0,
        ..tier_config(200)
    };
    let prior = ParticleBelief::for_scene_target(&scene, config, 5).unwrap();
    let (captured, commanded) = (
        front_view(&scene),
        view(&scene, [0.25, 0.25, 0.68], [0.7, 0.1, 0.55]),
    );
    let (a, b) = (
        prior.visibilities(&captured).unwrap(),
        prior.visibilities(&commanded).unwrap(),
    );
    assert!(
        a.iter().zip(&b).any(|(x, y)| x != y),
        "the views must differ"
    );
    // The same camera twice is the single-view update.
    let mut once = prior.clone();
    once.update(&captured, 0.9, None).unwrap();
    let mut twice = prior.clone();
    twice
        .update_from_views(&captured, std::slice::from_ref(&captured), 0.9, None)
        .unwrap();
    assert_eq!(once.weights(), twice.weights());
    // Two poses: w̃ = w [1 − p_det (ν_a + ν_b) / 2], normalised.
    let mut both = prior.clone();
    both.update_from_views(&captured, std::slice::from_ref(&commanded), 0.9, None)
        .unwrap();
    let unnormalised: Vec<f64> = prior
        .weights()
        .iter()
        .zip(a.iter().zip(&b))
        .map(|(w, (x, y))| w * (1.0 - 0.9 * (x + y) / 2.0))
        .collect();
    let total: f64 = unnormalised.iter().sum();
    for (got, want) in both.weights().iter().zip(&unnormalised) {
        assert!(
            (got - want / total).abs() < 1e-12,
            "{got} vs {}",
            want / total
        );
    }
}

#[test]
fn regression_a_wrong_answer_was_resampled_into_certainty() {
    let scene = shelf_scene();
    let config = BeliefConfig {
        // Resample at every update that leaves the observation weights uneven.
        resample_threshold: 1.0,
        ..tier_config(600)
    };
    let mut belief = ParticleBelief::for_scene_target(&scene, config, 9).unwrap();
    let view = front_view(&scene);
    let wrong = SemanticShaping::new(&SemanticAnswer::ranked(["cereal_box"]), 2.0).unwrap();
    belief.shape_semantically(&view, &wrong).unwrap();
    let outside = |b: &ParticleBelief| {
        let ell = b.semantic_likelihoods(&view, &wrong);
        let count = ell.iter().filter(|l| **l == 0.0).count();
        let mass: f64 = b
            .weights()
            .iter()
            .zip(&ell)
            .filter(|(_, l)| **l == 0.0)
            .map(|(w, _)| w)
            .sum();
        (count, mass)
    };
    let (count_before, mass_before) = outside(&belief);
    assert!(
        count_before > 300 && mass_before < 1e-3,
        "{count_before} {mass_before}"
    );
    // A failed look that resamples: the particles follow the observations, not the answer,
    // so the region the answer disfavours keeps its particles (and its ε-floored weight).
    let report = belief.update_failed_detection(&view, 0.9).unwrap();
    assert!(report.resampled);
    let (count_after, mass_after) = outside(&belief);
    assert!(
        count_after > 200,
        "{count_after} of 600 particles left outside the cone"
    );
    assert!(mass_after > 0.0 && mass_after < 1e-2, "{mass_after}");
    // A second answer naming another occluder is a vote beside the first, not a product.
    let other = SemanticShaping::new(&SemanticAnswer::ranked(["tea_box"]), 2.0).unwrap();
    belief.shape_semantically(&view, &other).unwrap();
    assert_eq!(belief.semantic_votes(), 2);
    let tea = belief.semantic_likelihoods(&view, &other);
    let cereal = belief.semantic_likelihoods(&view, &wrong);
    let mass = |ell: &[f64]| -> f64 {
        belief
            .weights()
            .iter()
            .zip(ell)
            .filter(|(_, l)| **l == 1.0)
            .map(|(w, _)| w)
            .sum()
    };
    assert!(
        mass(&tea) > 0.1 && mass(&cereal) > 0.1,
        "{} {}",
        mass(&tea),
        mass(&cereal)
    );
    // The observation weights never saw either answer.
    let observed_sum: f64 = belief.observation_weights().iter().sum();
    assert!((observed_sum - 1.0).abs() < 1e-9);
}

#[test]
fn regression_the_ghost_stood_inside_an_object_seen_later() {
    let scene = shelf_scene();
    let config = BeliefConfig {
        resample_threshold: 0.0,
        ..tier_config(400)
    };
    let mut belief = ParticleBelief::for_scene_target(&scene, config, 4).unwrap();
    // A later capture reveals a box at the back of the tier, where particles were drawn.
    let mut grown = scene.clone();
    let box_pose = Pose::from_parts(
        Translation3::new(0.82, -0.2, 0.56),
        UnitQuaternion::identity(),
    );
    grown
        .insert(imagine_tamp::geometry::SceneObject::new(
            "hidden_box",
            imagine_tamp::geometry::Shape::cuboid(0.08, 0.12, 0.12),
            box_pose,
        ))
        .unwrap();
    let inside: Vec<bool> = belief
        .particles()
        .iter()
        .map(|p| !is_free_supported(&grown, &belief, p.pose()))
        .collect();
    let overlapping = inside.iter().filter(|i| **i).count();
    assert!(overlapping > 0, "the box must cover some particles");
    // A known scene that leaves no hypothesis at all is taken to be wrong, not the belief.
    let mut buried = scene.clone();
    buried
        .insert(imagine_tamp::geometry::SceneObject::new(
            "slab",
            imagine_tamp::geometry::Shape::cuboid(0.4, 0.9, 0.1),
            Pose::from_parts(
                Translation3::new(0.7, 0.0, 0.56),
                UnitQuaternion::identity(),
            ),
        ))
        .unwrap();
    let mut unchanged = belief.clone();
    unchanged
        .update_failed_detection(&front_view(&buried), 0.0)
        .unwrap();
    for (after, before) in unchanged.weights().iter().zip(belief.weights()) {
        assert!((after - before).abs() < 1e-12, "{after} vs {before}");
    }
    // A look that says nothing (p_det = 0) still rules out what the known scene rules out.
    let view = front_view(&grown);
    belief.update_failed_detection(&view, 0.0).unwrap();
    for (w, overlaps) in belief.weights().iter().zip(&inside) {
        if *overlaps {
            assert_eq!(*w, 0.0);
        } else {
            assert!((w - 1.0 / (400 - overlapping) as f64).abs() < 1e-12);
        }
    }
}
