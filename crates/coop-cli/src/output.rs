//! The comparison table `coop run` prints, and writing to standard output.

use std::io::{ErrorKind, Write};

use coop_core::record::RunResult;
use serde_json::Value;

use crate::Failure;

/// Writes `text` to standard output. A reader that has gone away (a closed
/// pipe, as in `coop inspect run.mcap | head -3`) ends the output quietly,
/// as it would for `cat`; any other write error is a failure.
pub fn emit(text: &str) -> Result<(), Failure> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != ErrorKind::BrokenPipe => {
            Err(Failure::runtime(format!("cannot write to stdout: {e}")))
        }
        _ => Ok(()),
    }
}

/// `field` as one CSV field (RFC 4180): quoted, with quotes doubled, when
/// it holds a comma, a quote or a line break.
pub fn csv_field(field: &str) -> String {
    if field.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", field.replace('"', "\"\""))
    } else {
        field.to_owned()
    }
}

/// Formats one metric value for the table.
pub fn cell(v: &Value) -> String {
    match v {
        Value::Null => "-".into(),
        Value::Number(n) if n.is_u64() || n.is_i64() => n.to_string(),
        Value::Number(n) => format!("{:.3}", n.as_f64().unwrap_or(f64::NAN)),
        other => other.to_string(),
    }
}

/// Renders `rows` (first row = header) as aligned columns.
pub fn align(rows: &[Vec<String>]) -> String {
    let cols = rows.iter().map(Vec::len).max().unwrap_or(0);
    let widths: Vec<usize> = (0..cols)
        .map(|c| {
            rows.iter()
                .filter_map(|r| r.get(c))
                .map(String::len)
                .max()
                .unwrap_or(0)
        })
        .collect();
    let mut out = String::new();
    for r in rows {
        let line: Vec<String> = r
            .iter()
            .enumerate()
            .map(|(i, s)| {
                if i == 0 {
                    format!("{s:<w$}", w = widths[i])
                } else {
                    format!("{s:>w$}", w = widths[i])
                }
            })
            .collect();
        out.push_str(line.join("  ").trim_end());
        out.push('\n');
    }
    out
}

/// The final metrics of every variant, one row each, without the columns
/// `idle` names (metrics the scenario cannot change).
pub fn table(r: &RunResult, idle: &[&str]) -> String {
    let mut keys: Vec<String> = Vec::new();
    for v in &r.variants {
        for k in v.final_metrics.keys() {
            if !keys.contains(k) && !idle.contains(&k.as_str()) {
                keys.push(k.clone());
            }
        }
    }
    let mut rows = vec![std::iter::once("variant".to_owned())
        .chain(keys.iter().cloned())
        .collect::<Vec<_>>()];
    for v in &r.variants {
        let mut row = vec![v.name.clone()];
        for k in &keys {
            row.push(
                v.final_metrics
                    .get(k)
                    .map(cell)
                    .unwrap_or_else(|| "-".into()),
            );
        }
        rows.push(row);
    }
    format!(
        "{} ({}), seed {}, {} steps\n{}",
        r.scenario,
        r.kind,
        r.seed,
        r.steps,
        align(&rows)
    )
}
