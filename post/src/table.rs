//! The tables the commands write: a comment header naming the columns (with units), then whitespace-separated
//! rows at full precision, readable by numpy.loadtxt, gnuplot or a spreadsheet; [`read`] reads such a table back
//! (one that another tool wrote in the same form, as tools/bed-shear.py does).

use crate::error::{PostError, Result};
use std::io::Write;
use std::path::Path;

/// Write `columns` (equal lengths) under the header lines `comments` and the column names `names`.
pub fn write(path: &Path, comments: &[String], names: &[&str], columns: &[&[f64]]) -> Result<()> {
    let rows = columns.first().map_or(0, |c| c.len());
    assert!(columns.iter().all(|c| c.len() == rows), "columns of unequal length for {}", path.display());
    let mut out = String::new();
    for c in comments {
        out.push_str(&format!("# {c}\n"));
    }
    out.push_str(&format!("# {}\n", names.join(" ")));
    for r in 0..rows {
        let row: Vec<String> = columns.iter().map(|c| format!("{:e}", c[r])).collect();
        out.push_str(&row.join(" "));
        out.push('\n');
    }
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(PostError::io(format!("create {}", dir.display())))?;
    }
    std::fs::File::create(path)
        .and_then(|mut f| f.write_all(out.as_bytes()))
        .map_err(PostError::io(format!("write {}", path.display())))
}

/// A table read back: the column names of its last comment line, and its columns.
#[derive(Debug)]
pub struct Table {
    pub names: Vec<String>,
    pub columns: Vec<Vec<f64>>,
}

impl Table {
    /// The column named `name`, or an input error naming `option`, the file and the columns it has.
    pub fn column(&self, name: &str, option: &str, path: &Path) -> Result<&[f64]> {
        let k = self.names.iter().position(|n| n == name).ok_or_else(|| PostError::Input {
            option: option.into(),
            what: Some(path.display().to_string()),
            message: format!("no column '{name}' (its columns: {})", self.names.join(" ")),
        })?;
        Ok(&self.columns[k])
    }
}

/// Read a table in the form [`write`] writes: `# ` comment lines, the last of which names the columns, then rows
/// of as many numbers. `option` names the command-line option that gave the file, for the errors.
pub fn read(path: &Path, option: &str) -> Result<Table> {
    let bad =
        |message: String| PostError::Input { option: option.into(), what: Some(path.display().to_string()), message };
    let text = std::fs::read_to_string(path).map_err(|e| bad(format!("cannot be read: {e}")))?;
    let mut names = Vec::new();
    let mut columns: Vec<Vec<f64>> = Vec::new();
    for (n, line) in text.lines().enumerate() {
        if let Some(comment) = line.strip_prefix('#') {
            if columns.first().is_none_or(|c| c.is_empty()) {
                names = comment.split_whitespace().map(String::from).collect();
                columns = vec![Vec::new(); names.len()];
            }
            continue;
        }
        if line.trim().is_empty() {
            continue;
        }
        let row: Vec<f64> = line
            .split_whitespace()
            .map(|v| v.parse::<f64>().map_err(|_| bad(format!("line {}: '{v}' is not a number", n + 1))))
            .collect::<Result<_>>()?;
        if row.len() != names.len() || names.is_empty() {
            return Err(bad(format!(
                "line {}: {} numbers under a header of {} columns ({})",
                n + 1,
                row.len(),
                names.len(),
                names.join(" ")
            )));
        }
        for (c, v) in columns.iter_mut().zip(row) {
            c.push(v);
        }
    }
    Ok(Table { names, columns })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_written_table_reads_back_by_column_name() {
        let dir = std::env::temp_dir().join(format!("sedipost-table-{}", std::process::id()));
        let path = dir.join("t.dat");
        write(&path, &["a comment".into()], &["period", "crest"], &[&[0.0, 1.0], &[2.5, -1e-3]]).unwrap();
        let t = read(&path, "--x").unwrap();
        assert_eq!(t.column("period", "--x", &path).unwrap(), &[0.0, 1.0]);
        assert_eq!(t.column("crest", "--x", &path).unwrap(), &[2.5, -1e-3]);
        let e = t.column("phase", "--x", &path).unwrap_err().to_string();
        assert!(e.contains("no column 'phase'") && e.contains("period crest"), "{e}");
        std::fs::write(&path, "# period crest\n0 1 2\n").unwrap();
        let e = read(&path, "--x").unwrap_err().to_string();
        assert!(e.contains("line 2: 3 numbers under a header of 2 columns"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
