//! The commands' errors: the one of their own (a usage error, exit 2), and
//! how any error is told to the user.

use crate::replay::ReplayError;
use crate::scene::SceneFileError;

/// A usage error: exit status 2 (an out-of-range flag, for example).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// The exit status for an error: 2 for a usage error (a bad flag or scene
/// file), 1 for everything else.
pub fn exit_status(e: &anyhow::Error) -> u8 {
    let usage = e.chain().any(|c| {
        c.is::<UsageError>()
            || c.is::<SceneFileError>()
            || matches!(c.downcast_ref::<ReplayError>(), Some(ReplayError::SceneFile(_)))
    });
    if usage { 2 } else { 1 }
}

/// The error and its causes as one sentence, each cause once (a message
/// that already quotes its source does not repeat it).
pub fn describe(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let part = cause.to_string();
        if !text.contains(&part) {
            if !text.is_empty() {
                text.push_str(": ");
            }
            text.push_str(&part);
        }
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cause_already_quoted_is_not_repeated_and_scene_files_are_usage_errors() {
        let e = crate::scene::SceneFile::parse("{\"dtt\": 1}", std::path::Path::new("s.json")).unwrap_err();
        let e = anyhow::Error::from(e).context("replaying r.jsonl");
        let text = describe(&e);
        assert_eq!(text.matches("unknown field").count(), 1, "{text}");
        assert!(text.starts_with("replaying r.jsonl: scene file s.json"), "{text}");
        assert_eq!(exit_status(&e), 2);
        assert_eq!(exit_status(&anyhow::anyhow!("the remote was lost")), 1);
    }
}
