//! CSV files appended row by row as a run goes: one appender for every such file, and each
//! file's columns declared once as a table of (name, unit, value), so a column's name sits
//! next to the value written under it. Floats are written in shortest round-trip form
//! ([`fmt_f64`]); every row is one system call, so a kill leaves whole rows.

use crate::error::{Error, Result};
use crate::io::fmt_f64;
use std::io::Write;
use std::path::{Path, PathBuf};

/// A value in a row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cell {
    /// a float, shortest round-trip form
    F(f64),
    /// a count or index
    U(u64),
}

/// One column of a CSV file whose rows are made from a `T`.
pub struct Column<T: ?Sized> {
    /// header name (public: scripts read it)
    pub name: &'static str,
    /// unit, as `docs/outputs.md` gives it (empty for counts and ratios)
    pub unit: &'static str,
    /// the value of a row
    pub value: fn(&T) -> Cell,
}

/// The header line (without newline) of a column table.
pub fn header<T: ?Sized>(columns: &[Column<T>]) -> String {
    columns.iter().map(|c| c.name).collect::<Vec<_>>().join(",")
}

/// An appending CSV writer.
pub struct CsvAppender {
    path: PathBuf,
    file: std::fs::File,
    line: String,
}

impl CsvAppender {
    /// Open `path` for appending, writing `header` when the file is new or empty.
    pub fn open(path: &Path, header: &str) -> Result<Self> {
        let mut file = std::fs::OpenOptions::new().create(true).append(true).open(path).map_err(|e| Error::io(path, e))?;
        if file.metadata().map_err(|e| Error::io(path, e))?.len() == 0 {
            writeln!(file, "{header}").map_err(|e| Error::io(path, e))?;
        }
        Ok(CsvAppender { path: path.to_path_buf(), file, line: String::new() })
    }

    /// The file written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Append the row of `row` under `columns`.
    pub fn append<T: ?Sized>(&mut self, columns: &[Column<T>], row: &T) -> Result<()> {
        let l = &mut self.line;
        l.clear();
        for (n, c) in columns.iter().enumerate() {
            if n > 0 {
                l.push(',');
            }
            match (c.value)(row) {
                Cell::F(x) => fmt_f64(x, l),
                Cell::U(u) => l.push_str(&u.to_string()),
            }
        }
        l.push('\n');
        self.file.write_all(l.as_bytes()).map_err(|e| Error::io(&self.path, e))
    }
}

/// A CSV file whose rows are made from a `T` under a fixed column table: the header comes from
/// the table, and every row is written with it.
pub struct TableWriter<T: 'static> {
    columns: &'static [Column<T>],
    file: CsvAppender,
}

impl<T: 'static> TableWriter<T> {
    /// Open `path` for appending, writing the table's header when the file is new or empty.
    pub fn open(path: &Path, columns: &'static [Column<T>]) -> Result<Self> {
        Ok(TableWriter { columns, file: CsvAppender::open(path, &header(columns))? })
    }

    /// The file written.
    pub fn path(&self) -> &Path {
        self.file.path()
    }

    /// Append the row of `row`.
    pub fn write(&mut self, row: &T) -> Result<()> {
        self.file.append(self.columns, row)
    }
}
