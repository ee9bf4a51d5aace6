//! CSV input and output for the reference CLI: numeric tables with a header of interface names.
//!
//! Deliberately small: the files are plain numeric tables (`time,x,xdot,v[,F_measured]`), and
//! every rejection must carry the line number, which a hand-written reader gives for free.

use crate::model::scenario::Row;
use crate::model::Outputs;
use std::fmt;
use std::io::{self, Write};

/// A malformed CSV: the 1-based line and what is wrong with it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CsvError {
    /// 1-based line number (0 = the file as a whole).
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for CsvError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            write!(f, "{}", self.message)
        } else {
            write!(f, "line {}: {}", self.line, self.message)
        }
    }
}

impl std::error::Error for CsvError {}

/// A column the reader looks for, and whether its cells must be finite.
#[derive(Clone, Copy, Debug)]
pub struct Column {
    /// Header name.
    pub name: &'static str,
    /// Whether the column must be present.
    pub required: bool,
    /// Whether NaN/inf cells are accepted (a measured force may have dropouts).
    pub allow_non_finite: bool,
}

/// Parsed columns in the order they were asked for (`None` for a missing optional column).
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// One vector per requested column.
    pub columns: Vec<Option<Vec<f64>>>,
    /// Number of data rows.
    pub rows: usize,
    /// The 1-based line of each data row, so that a value refused later (e.g. out of the
    /// model's range) can still be traced to its line.
    pub lines: Vec<usize>,
}

/// Reads a numeric CSV. The header names the columns (extra columns are ignored); blank lines
/// and lines starting with `#` are skipped; the first requested column is the time and must be
/// strictly increasing. A leading UTF-8 byte-order mark is ignored.
pub fn read_table(text: &str, wanted: &[Column]) -> Result<Table, CsvError> {
    // Excel's "CSV UTF-8" and Windows Notepad start the file with a byte-order mark, which
    // would otherwise become part of the first column's name.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let (header_line, header) = lines.next().ok_or(CsvError {
        line: 0,
        message: "the file is empty (expected a header line)".into(),
    })?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let mut index = Vec::with_capacity(wanted.len());
    for col in wanted {
        let found = names.iter().position(|n| *n == col.name);
        if found.is_none() && col.required {
            // a CSV written with another delimiter has one column whose name holds them all
            let hint = [';', '\t', ' ']
                .into_iter()
                .find(|d| names.len() == 1 && header.contains(*d))
                .map(|d| {
                    format!(
                        "; the header looks {}-separated: the file must be comma-separated",
                        match d {
                            ';' => "semicolon",
                            '\t' => "tab",
                            _ => "space",
                        }
                    )
                })
                .unwrap_or_default();
            return Err(CsvError {
                line: header_line,
                message: format!(
                    "missing column `{}` (header has: {}){hint}",
                    col.name,
                    names.join(", ")
                ),
            });
        }
        index.push(found);
    }
    let mut columns: Vec<Option<Vec<f64>>> = index.iter().map(|i| i.map(|_| Vec::new())).collect();
    let mut rows = 0;
    let mut row_lines = Vec::new();
    let mut previous_time: Option<f64> = None;
    for (line, text) in lines {
        let cells: Vec<&str> = text.split(',').map(str::trim).collect();
        if cells.len() != names.len() {
            return Err(CsvError {
                line,
                message: format!("expected {} cells, found {}", names.len(), cells.len()),
            });
        }
        for (k, (col, idx)) in wanted.iter().zip(&index).enumerate() {
            let Some(idx) = *idx else { continue };
            let cell = cells[idx];
            let value: f64 = cell.parse().map_err(|_| CsvError {
                line,
                message: format!("column `{}`: `{}` is not a number", col.name, cell),
            })?;
            if !col.allow_non_finite && !value.is_finite() {
                return Err(CsvError {
                    line,
                    message: format!("column `{}`: `{}` is not finite", col.name, cell),
                });
            }
            if k == 0 {
                if let Some(prev) = previous_time {
                    if value <= prev {
                        return Err(CsvError {
                            line,
                            message: format!(
                                "time {value:e} does not increase (previous row: {prev:e})"
                            ),
                        });
                    }
                }
                previous_time = Some(value);
            }
            if let Some(v) = columns[k].as_mut() {
                v.push(value);
            }
        }
        rows += 1;
        row_lines.push(line);
    }
    if rows < 2 {
        return Err(CsvError {
            line: 0,
            message: format!("need at least two data rows (one step), found {rows}"),
        });
    }
    Ok(Table {
        columns,
        rows,
        lines: row_lines,
    })
}

/// The header of the CLI's output CSV: the time, then the inputs and outputs by interface name
/// (those of [`Outputs::NAMES`], in the model description's order).
pub fn output_header() -> String {
    let mut header = String::from("time,x,xdot,v,F_measured,F_desired");
    for name in Outputs::NAMES {
        header.push(',');
        header.push_str(name);
    }
    header
}

/// Writes one row with every number in Rust's shortest round-trip form, so a reader gets the
/// exact binary values back.
pub fn write_row(out: &mut impl Write, row: &Row) -> io::Result<()> {
    let i = &row.inputs;
    write!(
        out,
        "{:?},{:?},{:?},{:?},{:?},{:?}",
        row.time, i.x, i.xdot, i.v, i.f_measured, i.f_desired
    )?;
    for v in row.outputs.values() {
        write!(out, ",{v:?}")?;
    }
    out.write_all(b"\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    const COLS: [Column; 3] = [
        Column {
            name: "time",
            required: true,
            allow_non_finite: false,
        },
        Column {
            name: "x",
            required: true,
            allow_non_finite: false,
        },
        Column {
            name: "F",
            required: false,
            allow_non_finite: true,
        },
    ];

    #[test]
    fn another_delimiter_gets_a_hint() {
        for (text, word) in [
            ("time;x;F\n0;1;2\n1;2;3\n", "semicolon"),
            ("time\tx\tF\n0\t1\t2\n1\t2\t3\n", "tab"),
        ] {
            let e = read_table(text, &COLS).unwrap_err();
            assert_eq!(e.line, 1);
            assert!(
                e.message.contains(word) && e.message.contains("comma"),
                "{e}"
            );
        }
        // a comma-separated file missing a column gets no such hint
        let e = read_table("time,F\n0,1\n1,2\n", &COLS).unwrap_err();
        assert!(!e.message.contains("separated"), "{e}");
    }

    #[test]
    fn reads_columns_by_name_and_skips_comments() {
        let t = read_table("# c\nx,time,F\n1,0,NaN\n\n2,0.5,3\n", &COLS).unwrap();
        assert_eq!(t.rows, 2);
        assert_eq!(t.columns[0].as_ref().unwrap(), &vec![0.0, 0.5]);
        assert_eq!(t.columns[1].as_ref().unwrap(), &vec![1.0, 2.0]);
        assert!(t.columns[2].as_ref().unwrap()[0].is_nan());
    }

    #[test]
    fn a_byte_order_mark_is_not_part_of_the_first_name() {
        let t = read_table("\u{feff}time,x\n0,1\n1,2\n", &COLS).unwrap();
        assert_eq!(t.columns[0].as_ref().unwrap(), &vec![0.0, 1.0]);
        // only at the very start: inside the file it is a character like any other
        let e = read_table("time,x\n0,1\n\u{feff}1,2\n", &COLS).unwrap_err();
        assert_eq!(e.line, 3);
    }

    #[test]
    fn rows_keep_their_line_numbers() {
        let t = read_table("# c\ntime,x\n0,1\n\n# d\n1,2\n", &COLS).unwrap();
        assert_eq!(t.lines, vec![3, 6]);
    }

    #[test]
    fn extreme_numbers_are_written_in_exponent_form() {
        let e = read_table("time,x\n1e300,1\n1e299,2\n", &COLS).unwrap_err();
        assert!(
            e.message.contains("1e299") && e.message.contains("1e300"),
            "{e}"
        );
        let e = read_table("time,x\n0,1\n1,1e999\n", &COLS).unwrap_err();
        assert!(e.message.contains("`1e999`"), "{e}");
    }

    #[test]
    fn optional_column_may_be_missing() {
        let t = read_table("time,x\n0,1\n1,2\n", &COLS).unwrap();
        assert!(t.columns[2].is_none());
    }

    #[test]
    fn missing_column_names_it() {
        let e = read_table("time,y\n0,1\n1,1\n", &COLS).unwrap_err();
        assert_eq!(e.line, 1);
        assert!(e.message.contains("`x`"), "{e}");
    }

    #[test]
    fn non_numeric_cell_gives_its_line() {
        let e = read_table("time,x\n0,1\n1,abc\n", &COLS).unwrap_err();
        assert_eq!(e.line, 3);
        assert!(e.message.contains("abc"), "{e}");
    }

    #[test]
    fn non_finite_where_not_allowed_is_rejected() {
        let e = read_table("time,x\n0,1\n1,inf\n", &COLS).unwrap_err();
        assert_eq!(e.line, 3);
    }

    #[test]
    fn non_increasing_time_gives_its_line() {
        let e = read_table("time,x\n0,1\n1,1\n1,2\n", &COLS).unwrap_err();
        assert_eq!(e.line, 4);
        assert!(e.message.contains("does not increase"), "{e}");
    }

    #[test]
    fn ragged_row_is_rejected() {
        let e = read_table("time,x\n0,1\n1\n", &COLS).unwrap_err();
        assert_eq!(e.line, 3);
    }

    #[test]
    fn empty_file_is_rejected() {
        assert!(read_table("", &COLS).is_err());
        assert!(read_table("time,x\n0,1\n", &COLS).is_err());
    }
}
