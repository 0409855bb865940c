//! Which semantic scorer shapes the belief, and how hidden geometry is imagined.

/// The semantic section of a run config.
#[derive(Debug, Clone, PartialEq)]
pub enum SemanticConfig {
    /// No semantic shaping.
    None,
    /// A simulated VLM that answers correctly with probability `accuracy`.
    Simulated {
        /// Probability of naming the true occluder or cluster.
        accuracy: f64,
    },
    /// An OpenAI-compatible chat-completions endpoint (Ollama, vLLM, a hosted model).
    OpenAi {
        /// Base URL, e.g. `http://localhost:11434/v1`.
        endpoint: String,
        /// Model name.
        model: String,
        /// Environment variable holding the API key, if the endpoint needs one.
        api_key_env: Option<String>,
        /// Seconds per request.
        timeout_s: f64,
        /// Retries after a failed request.
        retries: usize,
    },
}

/// How the scene hypothesis fills in what the camera has not seen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImaginationKind {
    /// The simulator's object models for everything observed.
    KnownGeometry,
    /// Boxes and cylinders fitted to depth + segmentation, completed at the back.
    PrimitiveCompletion,
}
