//! Reading the PDDL files a run config names: the domain and its stream files, checked
//! against each other.

use std::path::Path;

use crate::pddl::ast::{Domain, StreamFile};
use crate::pddl::{
    Diagnostic, Severity, check_streams, declare_implicit_predicates, lower_domain, lower_stream,
    read_source,
};

/// The domain and stream files of a run, lowered and cross-checked.
#[derive(Debug, Clone)]
pub struct TaskFiles {
    /// The domain.
    pub domain: Domain,
    /// The stream files, in config order.
    pub streams: Vec<StreamFile>,
    /// Warnings met on the way.
    pub warnings: Vec<Diagnostic>,
}

/// Why the files could not be used: each entry is a full diagnostic or a message.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{}", .0.join("\n\n"))]
pub struct TaskFilesError(pub Vec<String>);

impl TaskFiles {
    /// Reads `domain` and `streams`, lowering each, declaring the predicates the stream files
    /// use but the domain does not (PDDLStream's habit, with a warning each), and checking
    /// every stream file against the domain (arities, cost functions).
    pub fn load(domain: &Path, streams: &[impl AsRef<Path>]) -> Result<TaskFiles, TaskFilesError> {
        let read = |p: &Path| read_source(p).map_err(|e| TaskFilesError(vec![e.to_string()]));
        let errors = |ds: Vec<Diagnostic>| {
            TaskFilesError(
                ds.into_iter()
                    .filter(|d| d.severity == Severity::Error)
                    .map(|d| d.to_string())
                    .collect(),
            )
        };
        let (mut domain, mut warnings) = lower_domain(&read(domain)?).map_err(|d| errors(d.0))?;
        let mut files = Vec::new();
        for path in streams {
            let (file, w) = lower_stream(&read(path.as_ref())?).map_err(|d| errors(d.0))?;
            warnings.extend(w);
            files.push(file);
        }
        let refs: Vec<&StreamFile> = files.iter().collect();
        warnings.extend(
            declare_implicit_predicates(&mut domain, &refs, None).map_err(|d| errors(d.0))?,
        );
        for file in &files {
            warnings.extend(check_streams(&domain, file).map_err(|d| errors(d.0))?);
        }
        Ok(TaskFiles {
            domain,
            streams: files,
            warnings,
        })
    }
}
