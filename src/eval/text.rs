//! Text output shared by the tables and reports: fixed-decimal numbers, Markdown tables, CSV
//! lines, pretty JSON, and atomic writing of a report's files.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::io::{write_atomic, IoError};

/// A number with fixed decimals, without a sign on zero.
pub(super) fn fixed(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => s,
    }
}

/// A Markdown table; `right[i]` right-aligns column i; `|` in cells is escaped.
pub(super) fn markdown_table(header: &[String], right: &[bool], rows: &[Vec<String>]) -> String {
    let line = |cells: &[String]| {
        let cells: Vec<String> = cells.iter().map(|c| c.replace('|', "\\|")).collect();
        format!("| {} |\n", cells.join(" | "))
    };
    let rule: Vec<String> = right
        .iter()
        .map(|&r| if r { "---:" } else { "---" }.to_string())
        .collect();
    let mut out = line(header) + &format!("|{}|\n", rule.join("|"));
    for r in rows {
        out += &line(r);
    }
    out
}

/// One CSV line (RFC 4180 quoting where needed).
pub(super) fn csv_line(fields: &[String]) -> String {
    let quoted: Vec<String> = fields
        .iter()
        .map(|f| {
            if f.contains([',', '"', '\n', '\r']) {
                format!("\"{}\"", f.replace('"', "\"\""))
            } else {
                f.clone()
            }
        })
        .collect();
    quoted.join(",") + "\n"
}

/// Pretty JSON with a final newline.
pub(super) fn json_text<T: Serialize>(value: &T) -> String {
    // the table types hold only strings, numbers and enums: serialising cannot fail
    serde_json::to_string_pretty(value).unwrap_or_default() + "\n"
}

/// Writes `<stem>.<ext>` into `dir` for every `(ext, text)`, each atomically, and returns the
/// paths.
pub(super) fn write_files(
    dir: &Path,
    stem: &str,
    files: &[(&str, &str)],
) -> Result<Vec<PathBuf>, IoError> {
    let mut out = Vec::new();
    for (ext, text) in files {
        let path = dir.join(format!("{stem}.{ext}"));
        write_atomic(&path, text.as_bytes())?;
        out.push(path);
    }
    Ok(out)
}

/// Writes a report as `<stem>.md` (`markdown`), `<stem>.csv` (`csv`) and `<stem>.json` (the
/// value's pretty JSON) into `dir`, each atomically, and returns the paths.
pub(super) fn write_report<T: Serialize>(
    dir: &Path,
    stem: &str,
    value: &T,
    markdown: &str,
    csv: &str,
) -> Result<Vec<PathBuf>, IoError> {
    write_files(
        dir,
        stem,
        &[("md", markdown), ("csv", csv), ("json", &json_text(value))],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_helpers_escape_and_format() {
        assert_eq!(fixed(-0.0001, 3), "0.000");
        assert_eq!(fixed(-1.8254, 3), "-1.825");
        assert_eq!(
            csv_line(&["a,b".into(), "say \"x\"".into(), "c".into()]),
            "\"a,b\",\"say \"\"x\"\"\",c\n"
        );
        let md = markdown_table(&["a|b".into()], &[true], &[vec!["1".into()]]);
        assert_eq!(md, "| a\\|b |\n|---:|\n| 1 |\n");
    }
}
