//! Datasets: a CSV file with a header, and a small JSON sidecar beside it.
//!
//! `DIR/NAME.csv` holds one row per example (numbers written in Rust's shortest
//! round-trip form, so a value reads back bit for bit; an empty cell is a missing
//! number). `DIR/NAME.json` says what the rows are: the layer, the seed and scenario
//! parameters that produced them, the lockerroom version, the hash of the server
//! parameters in force, the columns and their kinds, the counts, and the CSV's SHA-256,
//! so an edited or truncated CSV is refused rather than trained on.
//!
//! Reading never panics: every problem is a [`DatasetError`] naming the file, the line
//! and the column.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// The sidecar's `format` value.
pub const FORMAT: &str = "lockerroom-dataset";
/// The sidecar version this build reads and writes.
pub const VERSION: u32 = 1;

/// A column's kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// A number (f64); an empty cell is missing.
    Number,
    /// A word: no comma, quote, newline or surrounding space.
    Text,
}

#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Column {
    pub name: String,
    pub kind: Kind,
}

impl Column {
    pub fn number(name: &str) -> Column {
        Column {
            name: name.into(),
            kind: Kind::Number,
        }
    }
    pub fn text(name: &str) -> Column {
        Column {
            name: name.into(),
            kind: Kind::Text,
        }
    }
}

/// One cell.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Num(f64),
    Missing,
    Text(String),
}

impl Value {
    pub fn num(&self) -> Option<f64> {
        match self {
            Value::Num(v) => Some(*v),
            _ => None,
        }
    }
    pub fn text(&self) -> Option<&str> {
        match self {
            Value::Text(t) => Some(t),
            _ => None,
        }
    }
}

/// The sidecar.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DatasetMeta {
    pub format: String,
    pub version: u32,
    /// The layer the rows are for (`interception`).
    pub layer: String,
    /// The seed the collection ran from.
    pub seed: u64,
    /// The scenario's parameters, as the collector wrote them.
    pub scenario: serde_json::Value,
    pub lockerroom_version: String,
    /// SHA-256 of the server parameters in force (the `server_param` message), so rows
    /// from servers that disagree are not mixed unknowingly.
    pub server_params_hash: String,
    /// Where the rows came from (`embedded` or `HOST:PORT`).
    pub server: String,
    pub columns: Vec<Column>,
    pub rows: u64,
    /// Counts by outcome (or any other tally the layer keeps).
    pub counts: BTreeMap<String, u64>,
    /// SHA-256 of the CSV file's bytes.
    pub csv_sha256: String,
}

/// A dataset in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    pub meta: DatasetMeta,
    pub rows: Vec<Vec<Value>>,
}

/// Why a dataset could not be read or written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct DatasetError {
    /// The file.
    pub origin: String,
    /// 1-based line (the CSV's, or the sidecar's), when known.
    pub line: Option<usize>,
    /// The column, when it is about one.
    pub column: Option<String>,
    pub problem: String,
}

impl fmt::Display for DatasetError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.origin)?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
        }
        if let Some(c) = &self.column {
            write!(f, ": column {c}")?;
        }
        write!(f, ": {}", self.problem)
    }
}

fn err(origin: &str, line: Option<usize>, column: Option<&str>, problem: String) -> DatasetError {
    DatasetError {
        origin: origin.to_owned(),
        line,
        column: column.map(str::to_owned),
        problem,
    }
}

/// `sha256:HEX` of some bytes.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let d = Sha256::digest(bytes);
    let mut s = String::with_capacity(7 + 64);
    s.push_str("sha256:");
    for b in d {
        s.push_str(&format!("{b:02x}"));
    }
    s
}

fn text_ok(t: &str) -> bool {
    !t.is_empty() && t.trim() == t && !t.contains([',', '"', '\n', '\r'])
}

/// The CSV text of `rows` under `columns`.
pub fn to_csv(columns: &[Column], rows: &[Vec<Value>]) -> Result<String, DatasetError> {
    let mut out = String::new();
    let names: Vec<&str> = columns.iter().map(|c| c.name.as_str()).collect();
    for n in &names {
        if !text_ok(n) {
            return Err(err(
                "<csv>",
                Some(1),
                Some(n),
                "a column name must be a plain word".into(),
            ));
        }
    }
    out.push_str(&names.join(","));
    out.push('\n');
    for (r, row) in rows.iter().enumerate() {
        if row.len() != columns.len() {
            return Err(err(
                "<csv>",
                Some(r + 2),
                None,
                format!("{} cells, expected {}", row.len(), columns.len()),
            ));
        }
        for (k, (v, c)) in row.iter().zip(columns).enumerate() {
            if k > 0 {
                out.push(',');
            }
            match (v, c.kind) {
                (Value::Num(x), Kind::Number) => out.push_str(&format!("{x}")),
                (Value::Missing, Kind::Number) => {}
                (Value::Text(t), Kind::Text) if text_ok(t) => out.push_str(t),
                (Value::Text(t), Kind::Text) => {
                    return Err(err(
                        "<csv>",
                        Some(r + 2),
                        Some(&c.name),
                        format!("{t:?} is not a plain word"),
                    ));
                }
                _ => {
                    return Err(err(
                        "<csv>",
                        Some(r + 2),
                        Some(&c.name),
                        format!("a {:?} column cannot hold {v:?}", c.kind),
                    ));
                }
            }
        }
        out.push('\n');
    }
    Ok(out)
}

/// Reads CSV text whose header must be `columns`.
pub fn from_csv(
    text: &str,
    origin: &str,
    columns: &[Column],
) -> Result<Vec<Vec<Value>>, DatasetError> {
    let mut lines = text.split('\n').enumerate();
    let Some((_, header)) = lines.next() else {
        return Err(err(origin, Some(1), None, "empty file (no header)".into()));
    };
    let want: Vec<&str> = columns.iter().map(|c| c.name.as_str()).collect();
    let got: Vec<&str> = header.trim_end_matches('\r').split(',').collect();
    if got != want {
        return Err(err(
            origin,
            Some(1),
            None,
            format!(
                "header is {:?}, the sidecar says {:?}",
                got.join(","),
                want.join(",")
            ),
        ));
    }
    let mut rows = Vec::new();
    let mut ended = false;
    for (i, line) in lines {
        let line_no = i + 1;
        let line = line.trim_end_matches('\r');
        if line.is_empty() {
            ended = true;
            continue;
        }
        if ended {
            return Err(err(
                origin,
                Some(line_no),
                None,
                "a row after an empty line".into(),
            ));
        }
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != columns.len() {
            return Err(err(
                origin,
                Some(line_no),
                None,
                format!("{} cells, expected {}", cells.len(), columns.len()),
            ));
        }
        let mut row = Vec::with_capacity(cells.len());
        for (cell, c) in cells.iter().zip(columns) {
            let v = match c.kind {
                Kind::Number if cell.is_empty() => Value::Missing,
                Kind::Number => match cell.parse::<f64>() {
                    Ok(x) => Value::Num(x),
                    Err(_) => {
                        return Err(err(
                            origin,
                            Some(line_no),
                            Some(&c.name),
                            format!("{cell:?} is not a number"),
                        ));
                    }
                },
                Kind::Text if text_ok(cell) => Value::Text((*cell).to_owned()),
                Kind::Text => {
                    return Err(err(
                        origin,
                        Some(line_no),
                        Some(&c.name),
                        format!("{cell:?} is not a plain word"),
                    ));
                }
            };
            row.push(v);
        }
        rows.push(row);
    }
    if !text.is_empty() && !text.ends_with('\n') {
        return Err(err(
            origin,
            Some(text.split('\n').count()),
            None,
            "the last line has no newline (a truncated file?)".into(),
        ));
    }
    Ok(rows)
}

/// The two file names of a dataset `stem` in `dir`.
pub fn paths(dir: &Path, stem: &str) -> (PathBuf, PathBuf) {
    (
        dir.join(format!("{stem}.csv")),
        dir.join(format!("{stem}.json")),
    )
}

impl Dataset {
    /// A dataset whose sidecar's `rows` and `csv_sha256` are filled in from `rows`.
    pub fn new(mut meta: DatasetMeta, rows: Vec<Vec<Value>>) -> Result<Dataset, DatasetError> {
        let csv = to_csv(&meta.columns, &rows)?;
        meta.rows = rows.len() as u64;
        meta.csv_sha256 = sha256_hex(csv.as_bytes());
        meta.format = FORMAT.into();
        meta.version = VERSION;
        Ok(Dataset { meta, rows })
    }

    /// The index of a column.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.meta.columns.iter().position(|c| c.name == name)
    }

    /// The content hash (the CSV's SHA-256), as models record it.
    pub fn hash(&self) -> &str {
        &self.meta.csv_sha256
    }

    /// Writes `DIR/STEM.csv` and `DIR/STEM.json` (creating `DIR`).
    pub fn write(&self, dir: &Path, stem: &str) -> Result<(PathBuf, PathBuf), DatasetError> {
        let (csv_path, json_path) = paths(dir, stem);
        let io =
            |p: &Path, e: std::io::Error| err(&p.display().to_string(), None, None, e.to_string());
        std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
        let csv = to_csv(&self.meta.columns, &self.rows).map_err(|e| DatasetError {
            origin: csv_path.display().to_string(),
            ..e
        })?;
        let json = serde_json::to_string_pretty(&self.meta)
            .map_err(|e| err(&json_path.display().to_string(), None, None, e.to_string()))?;
        std::fs::write(&csv_path, csv).map_err(|e| io(&csv_path, e))?;
        std::fs::write(&json_path, json + "\n").map_err(|e| io(&json_path, e))?;
        Ok((csv_path, json_path))
    }

    /// Reads a dataset: `path` is its folder (holding `STEM.json`), or either file.
    pub fn read(path: &Path, stem: &str) -> Result<Dataset, DatasetError> {
        let (csv_path, json_path) = if path.is_dir() {
            paths(path, stem)
        } else {
            (path.with_extension("csv"), path.with_extension("json"))
        };
        let read = |p: &Path| {
            std::fs::read_to_string(p)
                .map_err(|e| err(&p.display().to_string(), None, None, e.to_string()))
        };
        let json = read(&json_path)?;
        let csv = read(&csv_path)?;
        Dataset::parse(
            &json,
            &json_path.display().to_string(),
            &csv,
            &csv_path.display().to_string(),
        )
    }

    /// Parses a sidecar and its CSV (the texts of [`Dataset::read`]'s files).
    pub fn parse(
        json: &str,
        json_origin: &str,
        csv: &str,
        csv_origin: &str,
    ) -> Result<Dataset, DatasetError> {
        let meta: DatasetMeta = serde_json::from_str(json).map_err(|e| {
            err(
                json_origin,
                Some(e.line()),
                None,
                format!("column {}: {e}", e.column()),
            )
        })?;
        if meta.format != FORMAT {
            return Err(err(
                json_origin,
                None,
                Some("format"),
                format!("{:?}, expected {FORMAT:?}", meta.format),
            ));
        }
        if meta.version != VERSION {
            return Err(err(
                json_origin,
                None,
                Some("version"),
                format!("{} (this build reads version {VERSION})", meta.version),
            ));
        }
        let hash = sha256_hex(csv.as_bytes());
        if hash != meta.csv_sha256 {
            return Err(err(
                csv_origin,
                None,
                None,
                format!(
                    "its SHA-256 is {hash}, the sidecar says {} (edited or truncated?)",
                    meta.csv_sha256
                ),
            ));
        }
        let rows = from_csv(csv, csv_origin, &meta.columns)?;
        if rows.len() as u64 != meta.rows {
            return Err(err(
                csv_origin,
                None,
                None,
                format!("{} rows, the sidecar says {}", rows.len(), meta.rows),
            ));
        }
        Ok(Dataset { meta, rows })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn sample() -> Dataset {
        let meta = DatasetMeta {
            format: String::new(),
            version: 0,
            layer: "interception".into(),
            seed: 7,
            scenario: serde_json::json!({"trials": 3}),
            lockerroom_version: "0.1.0".into(),
            server_params_hash: "sha256:00".into(),
            server: "embedded".into(),
            columns: vec![
                Column::number("a"),
                Column::text("label"),
                Column::number("b"),
            ],
            rows: 0,
            counts: BTreeMap::from([("save".into(), 1)]),
            csv_sha256: String::new(),
        };
        let rows = vec![
            vec![
                Value::Num(0.1),
                Value::Text("save".into()),
                Value::Num(-1e-300),
            ],
            vec![
                Value::Num(f64::MAX),
                Value::Text("goal".into()),
                Value::Missing,
            ],
        ];
        Dataset::new(meta, rows).unwrap()
    }

    #[test]
    fn round_trips_through_files() {
        let d = sample();
        let dir = std::env::temp_dir().join(format!("learn-ds-{}", std::process::id()));
        d.write(&dir, "trials").unwrap();
        let back = Dataset::read(&dir, "trials").unwrap();
        assert_eq!(back, d);
        let by_file = Dataset::read(&dir.join("trials.csv"), "ignored").unwrap();
        assert_eq!(by_file, d);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn an_edited_csv_is_refused_with_its_name() {
        let d = sample();
        let json = serde_json::to_string(&d.meta).unwrap();
        let csv = to_csv(&d.meta.columns, &d.rows)
            .unwrap()
            .replace("0.1", "0.2");
        let e = Dataset::parse(&json, "t.json", &csv, "t.csv").unwrap_err();
        assert_eq!(e.origin, "t.csv");
        assert!(e.problem.contains("SHA-256"), "{e}");
    }

    #[test]
    fn csv_errors_name_line_and_column() {
        let cols = [Column::number("a"), Column::text("label")];
        let e = from_csv("a,label\n1,save\nx,goal\n", "f.csv", &cols).unwrap_err();
        assert_eq!((e.line, e.column.as_deref()), (Some(3), Some("a")));
        assert_eq!(e.to_string(), "f.csv:3: column a: \"x\" is not a number");
        let e = from_csv("a,label\n1\n", "f.csv", &cols).unwrap_err();
        assert_eq!(e.line, Some(2));
        let e = from_csv("b,label\n", "f.csv", &cols).unwrap_err();
        assert_eq!(e.line, Some(1));
        let e = from_csv("a,label\n1,save", "f.csv", &cols).unwrap_err();
        assert!(e.problem.contains("truncated"), "{e}");
        let e = from_csv("a,label\n1, save\n", "f.csv", &cols).unwrap_err();
        assert_eq!(e.column.as_deref(), Some("label"));
    }

    #[test]
    fn sidecar_errors_name_the_field() {
        let d = sample();
        let csv = to_csv(&d.meta.columns, &d.rows).unwrap();
        let mut meta = d.meta.clone();
        meta.version = 9;
        let e = Dataset::parse(
            &serde_json::to_string(&meta).unwrap(),
            "s.json",
            &csv,
            "s.csv",
        )
        .unwrap_err();
        assert_eq!(e.column.as_deref(), Some("version"));
        let e = Dataset::parse("{\n  \"format\": 3\n}", "s.json", &csv, "s.csv").unwrap_err();
        assert_eq!(e.line, Some(2), "{e}");
    }
}
