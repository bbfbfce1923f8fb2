use std::path::PathBuf;

use thiserror::Error;

/// Errors of configuration loading, validation and running.
#[derive(Debug, Error)]
pub enum PipelineError {
    /// A TOML file did not parse or did not match the schema (unknown key, wrong type).
    #[error("{}:{line}:{column}: {message}", path.display())]
    Config {
        /// The file.
        path: PathBuf,
        /// 1-based line of the offending text (0 when unknown).
        line: usize,
        /// 1-based column (0 when unknown).
        column: usize,
        /// What was wrong, including the key where known.
        message: String,
    },
    /// A parameter is out of range.
    #[error("{}: invalid parameter: {message}", path.display())]
    Invalid {
        /// The file the parameter came from (or `<command line>`).
        path: PathBuf,
        /// What was wrong.
        message: String,
    },
    /// Reading or writing a file failed.
    #[error(transparent)]
    Io(#[from] rocktrack_io::IoError),
    /// The input cannot be used for the requested operation.
    #[error("{}: {message}", path.display())]
    Input {
        /// The input.
        path: PathBuf,
        /// What was wrong.
        message: String,
    },
}

impl PipelineError {
    /// Builds a [`PipelineError::Config`] from a TOML error on `text` read from `path`.
    pub(crate) fn from_toml(path: &std::path::Path, text: &str, err: &toml::de::Error) -> Self {
        let mut offset = err.span().map(|span| span.start);
        // Internally tagged tables (`[dataset] kind = ...`) lose their spans inside serde and
        // report the whole document (1:1): find the unknown key's own line instead.
        if offset.is_none_or(|o| o == 0)
            && let Some(name) = unknown_field(err.message())
            && let Some(at) = key_line(text, name)
        {
            offset = Some(at);
        }
        let (line, column) = offset.map_or((0, 0), |o| line_column(text, o));
        // toml's message is multi-line with a source excerpt; keep its first sentence only.
        let mut message = err
            .message()
            .lines()
            .next()
            .unwrap_or("invalid TOML")
            .to_string();
        if let Some(key) = err.span().and_then(|span| key_at(text, span.start))
            && !message.contains(&key)
        {
            message = format!("key `{key}`: {message}");
        }
        PipelineError::Config {
            path: path.to_path_buf(),
            line,
            column,
            message,
        }
    }

    /// An [`PipelineError::Invalid`] for `path`.
    pub(crate) fn invalid(path: &std::path::Path, message: impl std::fmt::Display) -> Self {
        PipelineError::Invalid {
            path: path.to_path_buf(),
            message: message.to_string(),
        }
    }
}

/// The dotted key assigned on the line containing `offset` (`table.key` when the line sits
/// under a `[table]` header), if the line is an assignment.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let before = text.get(..offset.min(text.len()))?;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    let line = text[start..].lines().next()?;
    let (key, _) = line.split_once('=')?;
    let key = key.trim().trim_matches('"');
    let table = text[..start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_string());
    Some(match table {
        Some(t) if !t.is_empty() => format!("{t}.{key}"),
        _ => key.to_string(),
    })
}

/// The name in serde's "unknown field `name`" message.
fn unknown_field(message: &str) -> Option<&str> {
    let rest = message.split_once("unknown field `")?.1;
    Some(rest.split_once('`')?.0)
}

/// The offset of the first line assigning `name` (`name = ...`, possibly quoted).
fn key_line(text: &str, name: &str) -> Option<usize> {
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let trimmed = line.trim_start();
        if let Some((key, _)) = trimmed.split_once('=')
            && key.trim().trim_matches('"') == name
        {
            return Some(offset + (line.len() - trimmed.len()));
        }
        offset += line.len();
    }
    None
}

fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = text.get(..offset.min(text.len())).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let column = before
        .rfind('\n')
        .map_or(before.len(), |i| before.len() - i - 1)
        + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_become_lines_and_columns() {
        assert_eq!(line_column("ab\ncd", 0), (1, 1));
        assert_eq!(line_column("ab\ncd", 4), (2, 2));
        // Not a character boundary: no panic.
        assert_eq!(line_column("é", 1).0, 1);
    }

    #[test]
    fn unknown_keys_of_tagged_tables_are_found_on_their_line() {
        assert_eq!(
            unknown_field("unknown field `bogus`, expected `a`"),
            Some("bogus")
        );
        let text = "[dataset]\nkind = \"synth\"\npreset = \"lab\"\nbogus = 3\n";
        let off = key_line(text, "bogus").unwrap();
        assert_eq!(line_column(text, off), (4, 1));
    }

    #[test]
    fn keys_are_found_under_their_table() {
        let text = "a = 1\n[shape]\nmax_blobs = \"x\"\n";
        let off = text.find("\"x\"").unwrap();
        assert_eq!(key_at(text, off).as_deref(), Some("shape.max_blobs"));
        assert_eq!(key_at(text, 0).as_deref(), Some("a"));
        assert_eq!(key_at("[t]\n", 1), None);
    }
}
