//! The stream runtime's boundary: binding checks, output validation, panic containment and
//! statistics, with test-double streams.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers outside #[test] functions

use std::sync::Arc;

use imagine_tamp::pddl::source::SourceFile;
use imagine_tamp::pddl::stream_file::lower_stream;
use imagine_tamp::streams::{
    BindError, Binding, BindingTable, OneShotStream, Stream, StreamArity, StreamContext,
    StreamError, StreamKind, StreamOutput, StreamParams, StreamResolver, StreamSet, Value,
};

const STREAMS: &str = "(define (stream doubles)
  (:stream sample-number :inputs (?a) :domain (thing ?a) :outputs (?n) :certified (num ?a ?n))
  (:stream check :inputs (?a) :domain (thing ?a) :certified (good ?a))
  (:function (price ?a) (thing ?a)))";

fn stream_file() -> imagine_tamp::pddl::ast::StreamFile {
    let source = SourceFile::new("doubles.pddl", STREAMS);
    lower_stream(&source).expect("stream file lowers").0
}

/// Resolves every name through a closure, standing in for built-ins and plugins.
struct Doubles(fn(&str) -> Arc<dyn Stream>);

impl StreamResolver for Doubles {
    fn resolve(&self, declared: &str, _binding: &Binding) -> Result<Arc<dyn Stream>, BindError> {
        Ok((self.0)(declared))
    }
}

fn all_bound() -> BindingTable {
    let mut table = BindingTable::new();
    for name in ["sample-number", "check", "price"] {
        table.insert(name, Binding::Builtin(name.into()));
    }
    table
}

fn well_behaved(name: &str) -> Arc<dyn Stream> {
    match name {
        "sample-number" => Arc::new(OneShotStream::new(
            name,
            StreamKind::Function,
            StreamArity::new(1, 1),
            |_, ctx| Ok(Some(StreamOutput::one(Value::Number(ctx.seed as f64)))),
        )),
        "check" => Arc::new(OneShotStream::new(
            name,
            StreamKind::Test,
            StreamArity::new(1, 0),
            |inputs, _| Ok((inputs[0].as_symbol() == Some("yes")).then(StreamOutput::holds)),
        )),
        _ => Arc::new(OneShotStream::new(
            name,
            StreamKind::Cost,
            StreamArity::new(1, 0),
            |_, _| Ok(Some(StreamOutput::cost(f64::NAN))),
        )),
    }
}

#[test]
fn calls_are_checked_and_counted() {
    let set = StreamSet::bind(&stream_file(), &all_bound(), &Doubles(well_behaved)).unwrap();
    let params = StreamParams::default();
    let ctx = StreamContext::symbolic(&params, 7);
    let sample = set.id("sample-number").unwrap();
    let out = set
        .call(sample, &[Value::Symbol("a".into())], &ctx, 4)
        .unwrap();
    assert_eq!(out, vec![StreamOutput::one(Value::Number(7.0))]);

    let check = set.id("check").unwrap();
    assert_eq!(
        set.call(check, &[Value::Symbol("yes".into())], &ctx, 1)
            .unwrap()
            .len(),
        1
    );
    assert!(
        set.call(check, &[Value::Symbol("no".into())], &ctx, 1)
            .unwrap()
            .is_empty()
    );

    // A NaN cost never reaches the planner.
    let price = set.id("price").unwrap();
    let err = set
        .cost(price, &[Value::Symbol("a".into())], &ctx)
        .unwrap_err();
    assert!(matches!(err, StreamError::BadOutput { .. }), "{err}");
    assert!(
        err.to_string().contains("cost NaN is not a finite"),
        "{err}"
    );

    // Wrong input count.
    let err = set.call(sample, &[], &ctx, 1).unwrap_err();
    assert!(matches!(err, StreamError::BadInput { .. }), "{err}");

    let stats = set.stats();
    let by_name = |n: &str| stats.iter().find(|(s, _)| s == n).unwrap().1;
    assert_eq!(by_name("sample-number").calls, 2);
    assert_eq!(by_name("sample-number").successes, 1);
    assert_eq!(by_name("sample-number").errors, 1);
    assert_eq!(by_name("check").successes, 1);
    assert_eq!(by_name("check").failures, 1);
    assert_eq!(by_name("price").errors, 1);
    assert_eq!(set.never_succeeded(), vec!["price".to_string()]);
}

#[test]
fn a_panicking_stream_is_contained() {
    fn panicking(name: &str) -> Arc<dyn Stream> {
        if name == "sample-number" {
            Arc::new(OneShotStream::new(
                name,
                StreamKind::Function,
                StreamArity::new(1, 1),
                |_, _| panic!("sampler exploded"),
            ))
        } else {
            well_behaved(name)
        }
    }
    let set = StreamSet::bind(&stream_file(), &all_bound(), &Doubles(panicking)).unwrap();
    let params = StreamParams::default();
    let ctx = StreamContext::symbolic(&params, 0);
    let id = set.id("sample-number").unwrap();
    let err = set
        .call(id, &[Value::Symbol("a".into())], &ctx, 1)
        .unwrap_err();
    assert_eq!(
        err,
        StreamError::Panicked {
            stream: "sample-number".into(),
            message: "sampler exploded".into()
        }
    );
    let batch = set.call_batch(id, &[vec![Value::Symbol("a".into())]], &ctx, 1);
    assert!(matches!(batch[0], Err(StreamError::Panicked { .. })));
}

#[test]
fn an_output_of_the_wrong_width_is_rejected() {
    fn too_wide(name: &str) -> Arc<dyn Stream> {
        if name == "sample-number" {
            Arc::new(OneShotStream::new(
                name,
                StreamKind::Function,
                StreamArity::new(1, 1),
                |_, _| {
                    Ok(Some(StreamOutput::values(vec![
                        Value::Number(1.0),
                        Value::Number(2.0),
                    ])))
                },
            ))
        } else {
            well_behaved(name)
        }
    }
    let set = StreamSet::bind(&stream_file(), &all_bound(), &Doubles(too_wide)).unwrap();
    let params = StreamParams::default();
    let ctx = StreamContext::symbolic(&params, 0);
    let id = set.id("sample-number").unwrap();
    let err = set
        .call(id, &[Value::Symbol("a".into())], &ctx, 1)
        .unwrap_err();
    assert_eq!(
        err.to_string(),
        "stream `sample-number` returned an invalid output: 2 values where the declaration has 1 outputs"
    );
}

#[test]
fn binding_mismatches_name_the_declaration() {
    fn wrong_arity(name: &str) -> Arc<dyn Stream> {
        if name == "check" {
            Arc::new(OneShotStream::new(
                name,
                StreamKind::Test,
                StreamArity::new(2, 0),
                |_, _| Ok(None),
            ))
        } else {
            well_behaved(name)
        }
    }
    let err = StreamSet::bind(&stream_file(), &all_bound(), &Doubles(wrong_arity)).unwrap_err();
    assert_eq!(
        err.to_string(),
        "doubles.pddl:3:12: stream `check` declares 1 inputs and 0 outputs but builtin:check \
         takes 2 inputs and gives 0 outputs"
    );

    fn wrong_kind(name: &str) -> Arc<dyn Stream> {
        if name == "price" {
            Arc::new(OneShotStream::new(
                name,
                StreamKind::Test,
                StreamArity::new(1, 0),
                |_, _| Ok(None),
            ))
        } else {
            well_behaved(name)
        }
    }
    let err = StreamSet::bind(&stream_file(), &all_bound(), &Doubles(wrong_kind)).unwrap_err();
    assert_eq!(
        err.to_string(),
        "doubles.pddl:4:15: stream `price` is declared as a cost but builtin:price is a test"
    );
}

#[test]
fn unbound_and_undeclared_names_are_errors() {
    let mut partial = BindingTable::new();
    partial.insert("sample-number", Binding::Builtin("sample-number".into()));
    let err = StreamSet::bind(&stream_file(), &partial, &Doubles(well_behaved)).unwrap_err();
    let text = err.to_string();
    assert!(
        text.starts_with("doubles.pddl:3:12: stream `check` is declared but not bound"),
        "{text}"
    );

    let mut extra = all_bound();
    extra.insert("sample-colour", Binding::Builtin("x".into()));
    let err = StreamSet::bind(&stream_file(), &extra, &Doubles(well_behaved)).unwrap_err();
    assert_eq!(
        err.to_string(),
        "the run config binds `sample-colour`, which the stream file does not declare \
         (declared: sample-number, check, price)"
    );
}
