//! The shipped object-search domain produces the paper's candidate skeletons: π1 = detect the
//! target then pick it, and π2-shaped skeletons that first move an occluder, with optimistic
//! placeholders for every continuous value; streams the skeleton cannot use are not
//! instantiated.

#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use std::path::Path;

use imagine_tamp::pddl::{check_problem, lower_domain, lower_problem, lower_stream, read_source};
use imagine_tamp::search::{SearchConfig, search};
use imagine_tamp::task::ground;
use imagine_tamp::task::optimistic::{OptimisticOptions, instantiate};

fn file(rel: &str) -> std::sync::Arc<imagine_tamp::pddl::SourceFile> {
    read_source(&Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)).expect("readable")
}

#[test]
fn skeletons_include_detect_first_and_move_occluder_first() {
    let (domain, _) = lower_domain(&file("domains/object-search/domain.pddl")).unwrap();
    let (problem, _) =
        lower_problem(&file("problems/object-search/shelf-hidden-soup.pddl")).unwrap();
    check_problem(&domain, &problem).unwrap();
    let (streams, _) = lower_stream(&file("streams/object-search.pddl")).unwrap();
    let optimistic =
        instantiate(&domain, &problem, &streams, &OptimisticOptions::default()).unwrap();
    assert_eq!(
        optimistic.irrelevant_streams,
        vec!["plan-motion".to_string()]
    );
    assert!(!optimistic.truncated);

    let task = ground(&domain, &optimistic.problem).unwrap();
    let config = SearchConfig {
        k: 10,
        ..SearchConfig::default()
    };
    let result = search(&task, &config).unwrap();
    assert_eq!(result.plans.len(), 10);
    let plans: Vec<Vec<String>> = result.plans.iter().map(|p| p.pddl(&task)).collect();
    let schemas = |plan: &[String]| -> Vec<String> {
        plan.iter()
            .map(|a| {
                a.trim_start_matches('(')
                    .split(' ')
                    .next()
                    .unwrap()
                    .to_string()
            })
            .collect()
    };
    // π1 comes first: the shortest skeleton.
    assert_eq!(schemas(&plans[0]), ["detect", "pick"]);
    assert!(plans[0][0].starts_with("(detect soup_can p-soup_can #v"));
    // π2: pick an occluder, place it in the region, then detect and pick the target.
    let pi2 = plans
        .iter()
        .find(|p| schemas(p) == ["pick", "place", "detect", "pick"])
        .expect("a move-the-occluder-first skeleton among the top 10");
    assert!(pi2[0].starts_with("(pick cereal_box") || pi2[0].starts_with("(pick tea_box"));
    assert!(pi2[1].contains("shelf_left #p"));
    assert!(pi2[3].starts_with("(pick soup_can"));
    // Costs never decrease.
    assert!(result.plans.windows(2).all(|w| w[0].cost <= w[1].cost));
}
