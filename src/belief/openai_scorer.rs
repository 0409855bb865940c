//! The `openai` scorer: any OpenAI-compatible chat-completions endpoint (Ollama, vLLM,
//! llama.cpp's server, a hosted model) asked about the current RGB observation.
//!
//! The request carries the image as a base64 PNG `image_url` part and a prompt naming the
//! target and the candidate occluders; the model is asked for JSON —
//! `{"ranking": ["name", …]}` or, when clusters are offered, `{"cluster": "name"}` — and a
//! plain list of names is accepted too. Transport failures, timeouts and HTTP 429/5xx are
//! retried; whatever still fails, and any answer that names no candidate, falls back to
//! [`SemanticAnswer::Abstain`] with the reason, so the search goes on without semantics.
//!
//! Plain `http://` endpoints work as built; `https://` needs ureq's TLS support, which this
//! build leaves out (a local Ollama or vLLM server speaks plain HTTP).

use std::time::Duration;

use serde_json::{Value, json};

use super::error::BeliefError;
use super::semantic_answer::SemanticAnswer;
use super::semantic_scorer::{SemanticQuery, SemanticScorer};

/// Where and how to ask.
#[derive(Clone, Debug, PartialEq)]
pub struct OpenAiConfig {
    /// Base URL of the API, up to and including `/v1` (e.g. `http://localhost:11434/v1`);
    /// `/chat/completions` is appended.
    pub base_url: String,
    /// Model name as the endpoint knows it.
    pub model: String,
    /// Bearer token, when the endpoint wants one.
    pub api_key: Option<String>,
    /// Limit on one whole request (connect, send, wait, read).
    pub timeout: Duration,
    /// Further tries after a transport failure, timeout or HTTP 429/5xx.
    pub retries: u32,
    /// Pause before each retry.
    pub retry_backoff: Duration,
    /// Sampling temperature (0: the most deterministic answer).
    pub temperature: f64,
    /// Upper bound on the answer's length in tokens.
    pub max_tokens: u32,
}

impl Default for OpenAiConfig {
    /// A local Ollama serving Qwen3-VL 32B (the paper's real-robot model), 30 s timeout,
    /// 2 retries 0.5 s apart, temperature 0, 300 tokens.
    fn default() -> Self {
        Self {
            base_url: "http://localhost:11434/v1".into(),
            model: "qwen3-vl:32b".into(),
            api_key: None,
            timeout: Duration::from_secs(30),
            retries: 2,
            retry_backoff: Duration::from_millis(500),
            temperature: 0.0,
            max_tokens: 300,
        }
    }
}

/// A semantic scorer behind an OpenAI-compatible chat-completions endpoint.
#[derive(Debug)]
pub struct OpenAiScorer {
    config: OpenAiConfig,
    endpoint: String,
    agent: ureq::Agent,
}

/// Why one request produced no usable response.
enum Failure {
    /// Worth another try (transport, timeout, 429, 5xx).
    Retryable(String),
    /// Not worth another try (4xx other than 429, a malformed response).
    Final(String),
}

impl OpenAiScorer {
    /// A scorer for `config`. Fails on an empty model, a URL that is not `http://…`, a
    /// non-finite temperature or a zero timeout.
    pub fn new(config: OpenAiConfig) -> Result<Self, BeliefError> {
        let invalid = |key, reason: String| Err(BeliefError::InvalidEndpoint { key, reason });
        if config.model.trim().is_empty() {
            return invalid("model", "must name the model to ask".into());
        }
        let base = config.base_url.trim().trim_end_matches('/');
        if base.starts_with("https://") {
            return invalid(
                "base_url",
                format!(
                    "`{base}`: https endpoints need TLS support, which this build of \
                     imagine-tamp leaves out; use a plain http:// endpoint (e.g. a local \
                     Ollama or vLLM server) or a local proxy"
                ),
            );
        }
        if !base.starts_with("http://") || base.len() <= "http://".len() {
            return invalid("base_url", format!("`{base}` is not an http:// URL"));
        }
        if !(config.temperature.is_finite() && config.temperature >= 0.0) {
            return invalid(
                "temperature",
                format!("{} must be finite and >= 0", config.temperature),
            );
        }
        if config.timeout.is_zero() {
            return invalid("timeout", "must be positive".into());
        }
        let endpoint = format!("{base}/chat/completions");
        let agent: ureq::Agent = ureq::Agent::config_builder()
            .timeout_global(Some(config.timeout))
            .http_status_as_error(false)
            .build()
            .into();
        Ok(Self {
            config,
            endpoint,
            agent,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &OpenAiConfig {
        &self.config
    }

    /// The URL requests go to.
    pub fn endpoint(&self) -> &str {
        &self.endpoint
    }

    /// The JSON body of the chat-completions request for `query`.
    pub fn request_body(&self, query: &SemanticQuery) -> Result<Value, BeliefError> {
        Ok(json!({
            "model": self.config.model,
            "temperature": self.config.temperature,
            "max_tokens": self.config.max_tokens,
            "messages": [
                {
                    "role": "system",
                    "content": "You help a robot find an object that is hidden from its \
                                camera. Answer with JSON only."
                },
                {
                    "role": "user",
                    "content": [
                        { "type": "text", "text": prompt(query) },
                        { "type": "image_url", "image_url": { "url": query.image.png_data_url()? } }
                    ]
                }
            ]
        }))
    }

    fn request_once(&self, body: &str) -> Result<String, Failure> {
        let mut request = self
            .agent
            .post(&self.endpoint)
            .header("Content-Type", "application/json");
        if let Some(key) = &self.config.api_key {
            request = request.header("Authorization", &format!("Bearer {key}"));
        }
        let mut response = request.send(body).map_err(|e| match e {
            ureq::Error::Timeout(_) => Failure::Retryable(format!(
                "timed out after {:.1} s",
                self.config.timeout.as_secs_f64()
            )),
            other => Failure::Retryable(format!("unreachable: {other}")),
        })?;
        let status = response.status().as_u16();
        let text = response.body_mut().read_to_string().map_err(|e| match e {
            ureq::Error::Timeout(_) => Failure::Retryable(format!(
                "timed out after {:.1} s while reading the answer",
                self.config.timeout.as_secs_f64()
            )),
            other => Failure::Retryable(format!("cannot read the answer: {other}")),
        })?;
        match status {
            200..=299 => Ok(text),
            429 | 500..=599 => Err(Failure::Retryable(format!(
                "HTTP {status}: {}",
                excerpt(&text)
            ))),
            _ => Err(Failure::Final(format!(
                "the endpoint refused the request with HTTP {status}: {}",
                excerpt(&text)
            ))),
        }
    }
}

impl SemanticScorer for OpenAiScorer {
    fn name(&self) -> String {
        format!("openai:{}", self.config.model)
    }

    fn score(&mut self, query: &SemanticQuery) -> Result<SemanticAnswer, BeliefError> {
        if query.candidates.is_empty() && query.clusters.is_empty() {
            return Ok(SemanticAnswer::abstain("no visible candidate to ask about"));
        }
        let body = self.request_body(query)?.to_string();
        let mut last = String::new();
        for attempt in 0..=self.config.retries {
            if attempt > 0 && !self.config.retry_backoff.is_zero() {
                std::thread::sleep(self.config.retry_backoff);
            }
            match self.request_once(&body) {
                Ok(text) => {
                    let answer =
                        message_content(&text).and_then(|content| parse_answer(&content, query));
                    return Ok(match answer {
                        Ok(answer) => answer,
                        Err(why) => SemanticAnswer::abstain(format!(
                            "{}: unparsable answer ({why}); continuing without semantics",
                            self.name()
                        )),
                    });
                }
                Err(Failure::Final(why)) => {
                    return Ok(SemanticAnswer::abstain(format!(
                        "{}: {why}; continuing without semantics",
                        self.name()
                    )));
                }
                Err(Failure::Retryable(why)) => last = why,
            }
        }
        Ok(SemanticAnswer::abstain(format!(
            "{} at {}: {last} ({} tries); continuing without semantics",
            self.name(),
            self.endpoint,
            self.config.retries + 1
        )))
    }
}

/// The user prompt for `query`.
pub fn prompt(query: &SemanticQuery) -> String {
    let target = &query.target;
    let mut text = format!(
        "A robot is searching for the {} (named \"{}\"). It is not visible in this image: it \
         is hidden behind some of the visible objects.\n",
        target.phrase(),
        target.name
    );
    if query.clusters.is_empty() {
        text.push_str("Visible objects that could hide it:\n");
        for c in &query.candidates {
            text.push_str(&format!("- \"{}\": {}\n", c.name, c.phrase()));
        }
        text.push_str(&format!(
            "Which of these objects most likely conceal the {}? Rank up to 4 of them, most \
             likely first, using the names in quotes. Answer only with JSON of the form \
             {{\"ranking\": [\"name\", ...]}}.",
            target.label.as_deref().unwrap_or(&target.name)
        ));
    } else {
        text.push_str("The visible objects form these groups:\n");
        for cluster in &query.clusters {
            let members: Vec<String> = cluster
                .members
                .iter()
                .map(|m| match query.candidates.iter().find(|c| &c.name == m) {
                    Some(c) => format!("{} ({})", c.name, c.phrase()),
                    None => m.clone(),
                })
                .collect();
            text.push_str(&format!("- \"{}\": {}\n", cluster.name, members.join(", ")));
        }
        text.push_str(
            "Which group most likely conceals it? Answer only with JSON of the form \
             {\"cluster\": \"name\"}.",
        );
    }
    text
}

/// The assistant message's text from a chat-completions response body.
pub fn message_content(body: &str) -> Result<String, String> {
    let value: Value =
        serde_json::from_str(body).map_err(|e| format!("the response is not JSON: {e}"))?;
    let content = value
        .get("choices")
        .and_then(|c| c.get(0))
        .and_then(|c| c.get("message"))
        .and_then(|m| m.get("content"))
        .ok_or_else(|| "the response has no choices[0].message.content".to_owned())?;
    match content {
        Value::String(s) => Ok(s.clone()),
        // Some servers answer with content parts.
        Value::Array(parts) => Ok(parts
            .iter()
            .filter_map(|p| p.get("text").and_then(Value::as_str))
            .collect::<Vec<_>>()
            .join("\n")),
        other => Err(format!("message content is {other}, not text")),
    }
}

/// Reads a model's answer: JSON `{"ranking": [...]}` / `{"cluster": "..."}` anywhere in the
/// text (code fences and prose around it are fine), or a plain list of candidate names one
/// per line or comma-separated. Names are matched to the query's candidates (or clusters)
/// by name or label, ignoring case; unknown names are dropped.
pub fn parse_answer(content: &str, query: &SemanticQuery) -> Result<SemanticAnswer, String> {
    if let Some(value) = first_json_object(content) {
        if !query.clusters.is_empty()
            && let Some(name) = value.get("cluster").and_then(Value::as_str)
        {
            return query
                .cluster_named(name)
                .map(|c| SemanticAnswer::cluster(c.members.clone()))
                .ok_or_else(|| format!("cluster `{}` is not one of the options", excerpt(name)));
        }
        let list = ["ranking", "ranked", "objects", "occluders"]
            .iter()
            .find_map(|key| value.get(*key).and_then(Value::as_array));
        if let Some(list) = list {
            let names: Vec<&str> = list.iter().filter_map(Value::as_str).collect();
            return ranked_from_names(&names, query);
        }
        return Err("the JSON has neither `ranking` nor `cluster`".into());
    }
    let items: Vec<&str> = content
        .split(['\n', ','])
        .map(|item| {
            item.trim()
                .trim_start_matches(|c: char| {
                    c.is_ascii_digit() || matches!(c, '.' | ')' | '-' | '*' | ' ')
                })
                .trim_matches(|c: char| matches!(c, '"' | '\'' | '`' | ' '))
        })
        .filter(|item| !item.is_empty())
        .collect();
    if items.is_empty() {
        return Err("the answer is empty".into());
    }
    if !query.clusters.is_empty() {
        if let [only] = items.as_slice()
            && let Some(cluster) = query.cluster_named(only)
        {
            return Ok(SemanticAnswer::cluster(cluster.members.clone()));
        }
        return Err(format!("`{}` names no cluster", excerpt(content)));
    }
    // A plain list counts only when every item is a candidate: prose mentioning names in
    // passing ("not behind the cereal box") must not be read as a ranking.
    if items
        .iter()
        .all(|item| query.candidate_named(item).is_some())
    {
        return ranked_from_names(&items, query);
    }
    Err(format!(
        "`{}` is neither the requested JSON nor a list of candidate names",
        excerpt(content)
    ))
}

fn ranked_from_names(names: &[&str], query: &SemanticQuery) -> Result<SemanticAnswer, String> {
    let known: Vec<String> = names
        .iter()
        .filter_map(|n| query.candidate_named(n))
        .map(|c| c.name.clone())
        .collect();
    if known.is_empty() {
        return Err(format!(
            "the ranking names no candidate ({} name(s) given)",
            names.len()
        ));
    }
    Ok(SemanticAnswer::ranked(known))
}

/// The first JSON object in `text`.
fn first_json_object(text: &str) -> Option<Value> {
    text.match_indices('{').find_map(|(start, _)| {
        let rest = text.get(start..)?;
        serde_json::Deserializer::from_str(rest)
            .into_iter::<Value>()
            .next()
            .and_then(Result::ok)
            .filter(Value::is_object)
    })
}

/// At most 200 characters of `text`, for error messages.
fn excerpt(text: &str) -> String {
    let trimmed = text.trim();
    match trimmed.char_indices().nth(200) {
        Some((cut, _)) => format!("{}…", trimmed.get(..cut).unwrap_or(trimmed)),
        None => trimmed.to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::belief::scorer_image::ScorerImage;
    use crate::belief::semantic_scorer::{ClusterOption, ObjectDescription};
    use crate::render::{RgbImage, Segmentation};

    fn describe(name: &str, label: &str) -> ObjectDescription {
        ObjectDescription {
            name: name.into(),
            label: Some(label.into()),
            colour: "red".into(),
            shape: "box".into(),
        }
    }

    fn query(clusters: Vec<ClusterOption>) -> SemanticQuery {
        let image = ScorerImage::verified(
            RgbImage::filled(2, 2, [0; 3]),
            &Segmentation::background(2, 2),
            None,
            "soup_can",
        )
        .unwrap();
        SemanticQuery {
            image,
            target: describe("soup_can", "soup can"),
            candidates: vec![
                describe("cereal_box", "cereal box"),
                describe("tea_box", "tea box"),
                describe("spice_jar", "spice jar"),
            ],
            clusters,
        }
    }

    #[test]
    fn json_rankings_are_read_through_fences_and_prose() {
        let q = query(Vec::new());
        let text = "Sure! ```json\n{\"ranking\": [\"tea_box\", \"Cereal Box\", \"lamp\"]}\n```";
        let answer = parse_answer(text, &q).unwrap();
        assert_eq!(
            answer,
            SemanticAnswer::Ranked(vec![("tea_box".into(), 1.0), ("cereal_box".into(), 0.1)])
        );
        assert!(parse_answer("{\"ranking\": [\"lamp\"]}", &q).is_err());
        assert!(parse_answer("{\"answer\": 3}", &q).is_err());
    }

    #[test]
    fn plain_lists_count_only_when_every_item_is_a_candidate() {
        let q = query(Vec::new());
        let answer = parse_answer("1. spice_jar\n2. tea box", &q).unwrap();
        assert_eq!(answer.top(), Some("spice_jar"));
        assert_eq!(answer.score("tea_box"), 0.1);
        assert!(parse_answer("It is not behind the cereal_box", &q).is_err());
        assert!(parse_answer("   ", &q).is_err());
    }

    #[test]
    fn cluster_answers_map_to_members() {
        let q = query(vec![
            ClusterOption {
                name: "A".into(),
                members: vec!["cereal_box".into()],
            },
            ClusterOption {
                name: "B".into(),
                members: vec!["tea_box".into(), "spice_jar".into()],
            },
        ]);
        let answer = parse_answer("{\"cluster\": \"b\"}", &q).unwrap();
        assert_eq!(
            answer,
            SemanticAnswer::Cluster(vec!["tea_box".into(), "spice_jar".into()])
        );
        assert_eq!(parse_answer("B", &q).unwrap().score("spice_jar"), 1.0);
        assert!(parse_answer("{\"cluster\": \"C\"}", &q).is_err());
        let prompt = prompt(&q);
        assert!(
            prompt.contains("\"B\": tea_box (tea box (red box))"),
            "{prompt}"
        );
    }

    #[test]
    fn message_content_accepts_strings_and_parts() {
        let body = r#"{"choices":[{"message":{"role":"assistant","content":"hi"}}]}"#;
        assert_eq!(message_content(body).unwrap(), "hi");
        let parts = r#"{"choices":[{"message":{"content":[{"type":"text","text":"a"}]}}]}"#;
        assert_eq!(message_content(parts).unwrap(), "a");
        assert!(message_content("not json").is_err());
        assert!(message_content(r#"{"choices":[]}"#).is_err());
    }

    #[test]
    fn configuration_is_checked() {
        let bad = |c: OpenAiConfig| OpenAiScorer::new(c).is_err();
        assert!(bad(OpenAiConfig {
            model: " ".into(),
            ..OpenAiConfig::default()
        }));
        assert!(bad(OpenAiConfig {
            base_url: "https://api.example.com/v1".into(),
            ..OpenAiConfig::default()
        }));
        assert!(bad(OpenAiConfig {
            base_url: "localhost:11434".into(),
            ..OpenAiConfig::default()
        }));
        let scorer = OpenAiScorer::new(OpenAiConfig {
            base_url: "http://127.0.0.1:8000/v1/".into(),
            ..OpenAiConfig::default()
        })
        .unwrap();
        assert_eq!(
            scorer.endpoint(),
            "http://127.0.0.1:8000/v1/chat/completions"
        );
    }
}
