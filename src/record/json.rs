//! JSON messages with JSON Schemas: the project's own message types and planner events.

use schemars::JsonSchema;
use schemars::generate::SchemaSettings;

/// The JSON Schema of `T` as Foxglove reads it: draft-07 with every definition inlined
/// (Foxglove does not follow `$ref`s), titled with the schema name.
pub(crate) fn schema_of<T: JsonSchema>(name: &str) -> Vec<u8> {
    let settings = SchemaSettings::draft07().with(|option| option.inline_subschemas = true);
    let mut schema = settings.into_generator().into_root_schema_for::<T>();
    schema.insert("title".to_owned(), name.into());
    // Serialising a schema (a JSON value) cannot fail; an empty schema accepts anything.
    serde_json::to_vec(&schema).unwrap_or_else(|_| b"{}".to_vec())
}

/// Schema name of planner events.
pub(crate) const PLANNER_EVENT_SCHEMA: &str = "imagine_tamp.PlannerEvent";

/// The schema of planner events: any JSON value (each event topic has its own shape, chosen
/// by the planner).
pub(crate) fn planner_event_schema() -> Vec<u8> {
    serde_json::json!({
        "$schema": "http://json-schema.org/draft-07/schema#",
        "title": PLANNER_EVENT_SCHEMA,
        "description": "A planner event of imagine-tamp; its shape depends on the topic",
    })
    .to_string()
    .into_bytes()
}
