//! Property tests: lowering never panics, whatever the input. Random bytes, soups of PDDL
//! tokens, and byte/token mutations of every corpus file (and the project's own PDDL files)
//! go through kind detection, domain/problem/stream lowering and problem checking.
//!
//! Case counts are small by default (the suite runs in seconds); set `PROPTEST_CASES` for a
//! long run.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

use imagine_tamp::pddl::ast::Domain;
use imagine_tamp::pddl::sexpr::source_from_bytes;
use imagine_tamp::pddl::{
    Diagnostic, SourceFile, check_problem, check_streams, detect_kind, lower_domain, lower_problem,
    lower_stream,
};
use proptest::prelude::*;

/// `PROPTEST_CASES` if set, else `default`.
fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Every rendering must work too: it windows lines and computes columns.
fn render(diagnostics: &[Diagnostic]) {
    for d in diagnostics {
        let text = d.to_string();
        assert!(
            text.contains(": error: ") || text.contains(": warning: "),
            "{text}"
        );
    }
}

/// Runs every lowering entry point on `file`; `domain` is a well-formed domain to check
/// problems and stream files against.
fn exercise(file: &Arc<SourceFile>, domain: Option<&Domain>) {
    let _ = detect_kind(file).map_err(|d| render(&[d]));
    match lower_domain(file) {
        Ok((d, warnings)) => {
            render(&warnings);
            // A mutated domain can still be bound to an empty problem.
            let p = SourceFile::new(
                "p.pddl",
                format!(
                    "(define (problem p) (:domain {}) (:goal (and)))",
                    d.name.text
                ),
            );
            if let Ok((p, _)) = lower_problem(&p) {
                let _ = check_problem(&d, &p);
            }
        }
        Err(e) => render(&e.0),
    }
    match lower_problem(file) {
        Ok((p, warnings)) => {
            render(&warnings);
            if let Some(d) = domain {
                match check_problem(d, &p) {
                    Ok(w) => render(&w),
                    Err(e) => render(&e.0),
                }
            }
        }
        Err(e) => render(&e.0),
    }
    match lower_stream(file) {
        Ok((s, _)) => {
            if let Some(d) = domain {
                let _ = check_streams(d, &s);
            }
        }
        Err(e) => render(&e.0),
    }
}

fn exercise_bytes(bytes: Vec<u8>, domain: Option<&Domain>) {
    match source_from_bytes("fuzz.pddl", bytes) {
        Ok(file) => exercise(&file, domain),
        Err(d) => render(&[d]),
    }
}

/// Corpus and project PDDL files, grouped by folder: (domain text if any, all files).
struct Corpus {
    files: Vec<(PathBuf, Vec<u8>)>,
    /// For each file, the index of a domain file lowered from the same folder, if any.
    domain_of: Vec<Option<usize>>,
    domains: Vec<Domain>,
}

fn pddl_files(root: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(root) else {
        return;
    };
    let mut entries: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            pddl_files(&path, out);
        } else if path.extension().is_some_and(|x| x == "pddl") {
            out.push(path);
        }
    }
}

fn corpus() -> &'static Corpus {
    static CORPUS: OnceLock<Corpus> = OnceLock::new();
    CORPUS.get_or_init(|| {
        let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut paths = Vec::new();
        let shared = manifest.join("../shared/corpora");
        if shared.is_dir() {
            pddl_files(&shared, &mut paths);
        } else {
            println!("skipping: ../shared not found");
        }
        for dir in ["domains", "problems", "streams"] {
            pddl_files(&manifest.join(dir), &mut paths);
        }
        let mut corpus = Corpus {
            files: Vec::new(),
            domain_of: Vec::new(),
            domains: Vec::new(),
        };
        let mut folder_domain: Vec<(PathBuf, usize)> = Vec::new();
        for path in &paths {
            let Ok(bytes) = std::fs::read(path) else {
                continue;
            };
            if let Ok(file) = source_from_bytes(&path.display().to_string(), bytes.clone())
                && let Ok((d, _)) = lower_domain(&file)
                && let Some(folder) = path.parent()
            {
                folder_domain.push((folder.to_path_buf(), corpus.domains.len()));
                corpus.domains.push(d);
            }
            corpus.files.push((path.clone(), bytes));
        }
        for (path, _) in &corpus.files {
            let folder = path.parent().map(Path::to_path_buf);
            let domain = folder_domain
                .iter()
                .find(|(f, _)| Some(f) == folder.as_ref())
                .map(|(_, i)| *i);
            corpus.domain_of.push(domain);
        }
        corpus
    })
}

const TOKENS: &[&str] = &[
    "(",
    "(",
    "(",
    ")",
    ")",
    ")",
    "define",
    "domain",
    "problem",
    "stream",
    ":requirements",
    ":strips",
    ":typing",
    ":adl",
    ":fluents",
    ":durative-actions",
    ":types",
    ":constants",
    ":predicates",
    ":functions",
    ":action",
    ":derived",
    ":parameters",
    ":precondition",
    ":effect",
    ":domain",
    ":objects",
    ":init",
    ":goal",
    ":metric",
    "minimize",
    "(total-cost)",
    ":stream",
    ":inputs",
    ":outputs",
    ":certified",
    ":rule",
    ":function",
    ":predicate",
    "and",
    "or",
    "not",
    "imply",
    "exists",
    "forall",
    "when",
    "increase",
    "decrease",
    "=",
    ">",
    "either",
    "-",
    "object",
    "number",
    "?x",
    "?y",
    "?",
    "a",
    "b",
    "on",
    "at",
    "start",
    "0",
    "1",
    "-1",
    "2.5",
    "1e9",
    "nan",
    ";",
    "\n",
    "\"",
    "é",
    "\0",
];

fn token_soup() -> impl Strategy<Value = String> {
    (
        any::<bool>(),
        prop::collection::vec(prop::sample::select(TOKENS), 0..120),
    )
        .prop_map(|(framed, tokens)| {
            let body = tokens.join(" ");
            if framed {
                format!("(define (domain d) {body})")
            } else {
                body
            }
        })
}

/// One edit of a file: delete, insert or swap bytes or whole tokens.
#[derive(Clone, Debug)]
enum Mutation {
    DeleteBytes(usize, usize),
    InsertToken(usize, &'static str),
    SwapBytes(usize, usize),
    DuplicateRange(usize, usize),
    FlipByte(usize, u8),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 1usize..16).prop_map(|(at, n)| Mutation::DeleteBytes(at, n)),
        (any::<usize>(), prop::sample::select(TOKENS))
            .prop_map(|(at, t)| Mutation::InsertToken(at, t)),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::SwapBytes(a, b)),
        (any::<usize>(), 1usize..64).prop_map(|(at, n)| Mutation::DuplicateRange(at, n)),
        (any::<usize>(), any::<u8>()).prop_map(|(at, b)| Mutation::FlipByte(at, b)),
    ]
}

fn apply(bytes: &mut Vec<u8>, m: &Mutation) {
    let len = bytes.len();
    if len == 0 {
        if let Mutation::InsertToken(_, t) = m {
            bytes.extend(t.as_bytes());
        }
        return;
    }
    match *m {
        Mutation::DeleteBytes(at, n) => {
            let at = at % len;
            bytes.drain(at..(at + n).min(len));
        }
        Mutation::InsertToken(at, t) => {
            let at = at % (len + 1);
            let token = format!(" {t} ");
            bytes.splice(at..at, token.bytes());
        }
        Mutation::SwapBytes(a, b) => bytes.swap(a % len, b % len),
        Mutation::DuplicateRange(at, n) => {
            let at = at % len;
            let chunk: Vec<u8> = bytes[at..(at + n).min(len)].to_vec();
            bytes.splice(at..at, chunk);
        }
        Mutation::FlipByte(at, b) => bytes[at % len] = b,
    }
}

/// Token-level edits keep the file mostly well-formed, so they reach deeper checks.
fn token_edit(text: &str, at: usize, op: u8, token: &str) -> String {
    let mut tokens: Vec<&str> = text
        .split_inclusive(|c: char| c.is_whitespace() || c == '(' || c == ')')
        .collect();
    if tokens.is_empty() {
        return token.to_string();
    }
    let i = at % tokens.len();
    match op % 3 {
        0 => {
            tokens.remove(i);
        }
        1 => tokens.insert(i, token),
        _ => {
            let j = (i * 7 + 3) % tokens.len();
            tokens.swap(i, j);
        }
    }
    tokens.concat()
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: cases(2000),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        exercise_bytes(bytes, None);
    }

    #[test]
    fn token_soups_never_panic(text in token_soup()) {
        let domain = corpus().domains.first();
        exercise(&SourceFile::new("soup.pddl", text), domain);
    }

    #[test]
    fn byte_mutations_of_corpus_files_never_panic(
        pick in any::<usize>(),
        edits in prop::collection::vec(mutation(), 1..4),
    ) {
        let corpus = corpus();
        if corpus.files.is_empty() {
            return Ok(());
        }
        let i = pick % corpus.files.len();
        let mut bytes = corpus.files[i].1.clone();
        for m in &edits {
            apply(&mut bytes, m);
        }
        let domain = corpus.domain_of[i].and_then(|d| corpus.domains.get(d));
        exercise_bytes(bytes, domain);
    }

    #[test]
    fn token_mutations_of_corpus_files_never_panic(
        pick in any::<usize>(),
        edits in prop::collection::vec((any::<usize>(), any::<u8>(), prop::sample::select(TOKENS)), 1..4),
    ) {
        let corpus = corpus();
        if corpus.files.is_empty() {
            return Ok(());
        }
        let i = pick % corpus.files.len();
        let mut text = String::from_utf8_lossy(&corpus.files[i].1).into_owned();
        for (at, op, token) in &edits {
            text = token_edit(&text, *at, *op, token);
        }
        let domain = corpus.domain_of[i].and_then(|d| corpus.domains.get(d));
        exercise(&SourceFile::new("mutated.pddl", text), domain);
    }
}

#[test]
fn unmutated_corpus_files_are_exercised() {
    let corpus = corpus();
    for (i, (path, bytes)) in corpus.files.iter().enumerate() {
        let domain = corpus.domain_of[i].and_then(|d| corpus.domains.get(d));
        let file = source_from_bytes(&path.display().to_string(), bytes.clone()).unwrap();
        exercise(&file, domain);
    }
    if Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared")).is_dir() {
        assert!(corpus.files.len() > 150, "{}", corpus.files.len());
        assert!(corpus.domains.len() > 70, "{}", corpus.domains.len());
    }
}
