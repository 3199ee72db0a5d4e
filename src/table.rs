//! CSV output readable by FMPy users (pandas/numpy): one header line of `name [unit]`
//! columns, then numbers.

use std::io::Write;
use std::path::Path;

/// A column-oriented table of f64 with named, unit-labelled columns.
pub struct Table {
    /// Column headers, e.g. `t [s]`.
    pub header: Vec<String>,
    /// Rows of values.
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// Empty table with the given headers.
    pub fn new(header: &[&str]) -> Table {
        Table {
            header: header.iter().map(|s| s.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Append one row.
    pub fn push(&mut self, row: Vec<f64>) {
        debug_assert_eq!(row.len(), self.header.len());
        self.rows.push(row);
    }

    /// Column k as (x, y) points against column 0.
    pub fn points(&self, k: usize) -> Vec<(f64, f64)> {
        self.rows.iter().map(|r| (r[0], r[k])).collect()
    }

    /// Write as CSV.
    pub fn write(&self, path: &Path) -> Result<(), String> {
        let mut f = std::io::BufWriter::new(
            std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?,
        );
        let io = |e: std::io::Error| format!("{}: {e}", path.display());
        writeln!(f, "{}", self.header.join(",")).map_err(io)?;
        for r in &self.rows {
            let line: Vec<String> = r.iter().map(|v| format!("{v:.9e}")).collect();
            writeln!(f, "{}", line.join(",")).map_err(io)?;
        }
        Ok(())
    }

    /// Read a CSV written by [`Table::write`] (one header line, numbers).
    pub fn read(path: &Path) -> Result<Table, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let header: Vec<String> = lines
            .next()
            .ok_or_else(|| format!("{}: empty", path.display()))?
            .split(',')
            .map(|s| s.trim().to_string())
            .collect();
        let mut tab = Table {
            header,
            rows: Vec::new(),
        };
        for (i, l) in lines.enumerate() {
            let row: Vec<f64> = l
                .split(',')
                .map(|v| {
                    v.trim().parse::<f64>().map_err(|_| {
                        format!("{}: line {}: not a number: '{v}'", path.display(), i + 2)
                    })
                })
                .collect::<Result<_, _>>()?;
            tab.rows.push(row);
        }
        Ok(tab)
    }
}
