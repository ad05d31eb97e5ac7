//! The tables the commands write: a comment header naming the columns (with units), then whitespace-separated
//! rows at full precision, readable by numpy.loadtxt, gnuplot or a spreadsheet.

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
