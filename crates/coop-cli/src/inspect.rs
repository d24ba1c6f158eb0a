//! `coop inspect`: what a coop log holds.

use std::fmt::Write;
use std::path::PathBuf;

use clap::Args;
use coop_core::record::mcap::read_log;
use serde_json::Value;

use crate::output::{align, cell, emit};
use crate::Failure;

/// `coop inspect`.
#[derive(Args)]
pub struct InspectArgs {
    /// The MCAP log written by `coop run -o`.
    pub log: PathBuf,
    /// Print only the resolved scenario TOML stored in the log (feed it back
    /// to `coop run` with the printed seed to repeat the run).
    #[arg(long)]
    pub scenario: bool,
}

pub fn inspect(args: InspectArgs) -> Result<(), Failure> {
    let bytes = crate::input::read_log_file(&args.log).map_err(Failure::input)?;
    let log = read_log(&bytes, false)
        .map_err(|e| Failure::input(format!("{}: {e}", args.log.display())))?;
    if args.scenario {
        return match log.coop("scenario_toml") {
            Some(toml) => emit(toml),
            None => Err(Failure::input(format!(
                "{}: the log holds no scenario to print",
                args.log.display()
            ))),
        };
    }
    let g = |k: &str| log.coop(k).unwrap_or("?").to_owned();
    // Writing to a String cannot fail.
    let mut text = String::new();
    let _ = writeln!(text, "log:      {}", args.log.display());
    let _ = writeln!(text, "written by coop {}", g("coop_version"));
    let _ = writeln!(text, "scenario: {} ({})", g("scenario"), g("kind"));
    let _ = writeln!(text, "seed:     {}", g("seed"));
    let _ = writeln!(text, "steps:    {}", g("steps"));
    let _ = writeln!(
        text,
        "repeat:   coop inspect {} --scenario > s.toml && coop run s.toml --seed {}",
        shell_word(&args.log.display().to_string()),
        g("seed")
    );
    text.push('\n');
    let mut rows = vec![vec![
        "channel".to_owned(),
        "schema".into(),
        "encoding".into(),
        "messages".into(),
    ]];
    for c in &log.channels {
        rows.push(vec![
            c.topic.clone(),
            c.schema.clone(),
            format!("{}/{}", c.schema_encoding, c.message_encoding),
            c.count.to_string(),
        ]);
    }
    text.push_str(&align(&rows));
    if let Ok(summary) = log.summary() {
        text.push_str("\nfinal metrics:\n");
        let mut keys: Vec<String> = Vec::new();
        let variants = summary["variants"].as_object().cloned().unwrap_or_default();
        for v in variants.values() {
            for k in v["final"].as_object().into_iter().flat_map(|o| o.keys()) {
                if !keys.contains(k) {
                    keys.push(k.clone());
                }
            }
        }
        let mut rows = vec![std::iter::once("variant".to_owned())
            .chain(keys.iter().cloned())
            .collect::<Vec<_>>()];
        for (name, v) in &variants {
            let mut row = vec![name.clone()];
            for k in &keys {
                row.push(cell(v["final"].get(k).unwrap_or(&Value::Null)));
            }
            rows.push(row);
        }
        text.push_str(&align(&rows));
    }
    emit(&text)
}

/// `word` as one shell word: as it is when it holds nothing a shell would
/// split or expand, else in single quotes.
fn shell_word(word: &str) -> String {
    let plain = !word.is_empty()
        && word
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-./,:@%+=".contains(c));
    if plain {
        word.to_owned()
    } else {
        format!("'{}'", word.replace('\'', r"'\''"))
    }
}

#[cfg(test)]
mod tests {
    use super::shell_word;

    #[test]
    fn paths_are_quoted_only_where_a_shell_needs_it() {
        assert_eq!(shell_word("runs/a-1.mcap"), "runs/a-1.mcap");
        assert_eq!(shell_word("my run.mcap"), "'my run.mcap'");
        assert_eq!(shell_word("it's.mcap"), r"'it'\''s.mcap'");
        assert_eq!(shell_word("$HOME/x"), "'$HOME/x'");
    }
}
